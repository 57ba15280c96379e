import numpy as np
import pytest

from arena.observation import (
    FrameStack,
    ObservationSpec,
    area_weights,
    crop,
    preprocess,
    resize_area,
    round_half_up,
)


def test_area_weights_by_hand():
    # 3 cells into 2: each output covers 1.5 input cells.
    np.testing.assert_allclose(area_weights(3, 2), [[2 / 3, 1 / 3, 0], [0, 1 / 3, 2 / 3]])
    for n_in, n_out in [(120, 84), (160, 84), (7, 7), (5, 9)]:
        np.testing.assert_allclose(area_weights(n_in, n_out).sum(axis=1), 1.0)


def test_resize_integer_ratio_is_block_mean():
    frame = np.arange(16, dtype=np.uint8).reshape(4, 4)
    np.testing.assert_allclose(resize_area(frame, 2, 2), [[2.5, 4.5], [10.5, 12.5]])


def test_resize_fractional_by_hand():
    frame = np.array([[0, 3, 6], [3, 6, 9]], dtype=np.uint8)
    # Row means [1.5, 4.5, 7.5]; halves of width 1.5: (1.5 + 0.5 * 4.5) / 1.5, mirror.
    np.testing.assert_allclose(resize_area(frame, 1, 2), [[2.5, 6.5]])


def test_resize_keeps_mean_of_constant_and_total():
    frame = np.random.default_rng(0).integers(0, 256, (120, 160)).astype(np.uint8)
    out = resize_area(frame, 84, 84)
    assert out.shape == (84, 84)
    assert out.mean() == pytest.approx(frame.mean())
    np.testing.assert_allclose(resize_area(np.full((120, 160), 7, np.uint8), 84, 84), 7.0)


def test_crop_margins():
    frame = np.arange(30).reshape(5, 6)
    np.testing.assert_array_equal(crop(frame, (1, 2, 0, 3)), frame[1:3, 0:3])


def test_round_half_up():
    np.testing.assert_array_equal(round_half_up(np.array([0.5, 1.5, 2.49, 254.5])),
                                  [1, 2, 2, 255])


def test_preprocess_crop_then_resize_uint8():
    screen = np.zeros((4, 6), np.uint8)
    screen[1:3, 1:5] = [[1, 2, 3, 4], [2, 3, 4, 5]]
    spec = ObservationSpec(1, 1, 2, screen=(6, 4), crop=(1, 1, 1, 1), frames="uint8")
    # Cropped [[1,2,3,4],[2,3,4,5]] -> block means 2.0 and 4.0; float mode keeps them too.
    np.testing.assert_array_equal(preprocess(screen, spec), [[2.0, 4.0]])
    spec = ObservationSpec(1, 1, 1, screen=(6, 4), crop=(1, 2, 1, 4), frames="uint8")
    assert preprocess(screen, spec)[0, 0] == 1.0  # single pixel 1
    spec = ObservationSpec(1, 1, 1, screen=(6, 4), crop=(1, 1, 1, 3))
    assert preprocess(screen, spec)[0, 0] == 2.0  # mean of 1, 2, 2, 3


def _screens():
    return [np.full((4, 4), v, np.uint8) for v in (10, 20, 30)]


def test_stack_repeats_first_frame_then_shifts_oldest_first():
    stack = FrameStack(ObservationSpec(3, 2, 2, screen=(4, 4)))
    a, b, c = _screens()
    np.testing.assert_array_equal(stack.reset(a)[:, 0, 0], [10, 10, 10])
    np.testing.assert_array_equal(stack.push(b)[:, 0, 0], [10, 10, 20])
    np.testing.assert_array_equal(stack.push(c)[:, 0, 0], [10, 20, 30])
    np.testing.assert_array_equal(stack.reset(c)[:, 0, 0], [30, 30, 30])


def test_stack_zeros_start():
    stack = FrameStack(ObservationSpec(3, 2, 2, screen=(4, 4), stack_start="zeros"))
    a, b, _ = _screens()
    np.testing.assert_array_equal(stack.reset(a)[:, 0, 0], [0, 0, 10])
    np.testing.assert_array_equal(stack.push(b)[:, 0, 0], [0, 10, 20])


@pytest.mark.parametrize("kwargs", [
    {"channels": 0}, {"crop": (60, 60, 0, 0)}, {"stack_start": "ones"}, {"frames": "int"},
    {"crop": (-1, 0, 0, 0)},
])
def test_bad_specs_refused(kwargs):
    with pytest.raises(ValueError):
        ObservationSpec(**kwargs)
