"""A HIL/FIL run takes a ROS domain nobody else on the machine holds (the tests' lock files)."""
import fcntl
import os

from quad_experiments import hil


def test_private_domain_skips_a_domain_held_by_a_test_session():
    start = os.getpid() % 40
    held = 60 + start
    fd = os.open(f'/tmp/quad_attitude_control_ros_domain_{held}.lock', os.O_CREAT | os.O_RDWR,
                 0o666)
    try:
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            pass                         # already held by another session: just as good
        got = int(hil.private_domain())
        assert 60 <= got < 100 and got != held
    finally:
        os.close(fd)
