from arena.actions import JOINT_BUTTONS, joint_action, joint_name, split_action


def test_joint_action_contract():
    # DESIGN.md: joint = 2 * mover + shooter; buttons [MOVE_LEFT, MOVE_RIGHT, ATTACK].
    assert [joint_name(a) for a in range(6)] == [
        "stay+hold", "stay+shoot", "left+hold", "left+shoot", "right+hold", "right+shoot"]
    assert JOINT_BUTTONS == ([0, 0, 0], [0, 0, 1], [1, 0, 0], [1, 0, 1], [0, 1, 0], [0, 1, 1])
    for m in range(3):
        for s in range(2):
            assert split_action(joint_action(m, s)) == (m, s)
