from arena.actions import JOINT_BUTTONS, joint_action, joint_name, split_action


def test_joint_action_contract():
    # DESIGN.md: joint = 2 * mover + shooter; buttons [MOVE_LEFT, MOVE_RIGHT, ATTACK].
    assert [joint_name(a) for a in range(6)] == [
        "stay+hold", "stay+shoot", "left+hold", "left+shoot", "right+hold", "right+shoot"]
    assert JOINT_BUTTONS == ([0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1], [0, 1, 0], [0, 1, 1])
    for m in range(3):
        for s in range(2):
            assert split_action(joint_action(m, s)) == (m, s)


def test_joint_policy_as_a_role_by_hand():
    import numpy as np

    from arena.actions import role_values, softmax

    # Joint probabilities for stay+hold, stay+shoot, left+hold, left+shoot, right+hold, ...
    p = np.array([0.1, 0.2, 0.3, 0.1, 0.2, 0.1])
    logits = np.log(p) + 3.0  # any shift: logits
    np.testing.assert_allclose(softmax(role_values(logits, "logits", "mover")), [0.3, 0.4, 0.3])
    np.testing.assert_allclose(softmax(role_values(logits, "logits", "shooter")), [0.6, 0.4])
    q = np.array([1.0, 5.0, 2.0, 0.0, 7.0, -1.0])
    np.testing.assert_array_equal(role_values(q, "q_values", "mover"), [5.0, 2.0, 7.0])
    np.testing.assert_array_equal(role_values(q, "q_values", "shooter"), [7.0, 5.0])
    batch = np.stack([q, q + 1])
    assert role_values(batch, "q_values", "mover").shape == (2, 3)
