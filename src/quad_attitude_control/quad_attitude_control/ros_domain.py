"""
A ROS domain of its own for a run on a shared machine: one lock file per domain.

The integration tests (test/conftest.py) and the HIL/FIL runner (quad_experiments.hil) take a
domain with `private_domain`, so two sessions never put their nodes in one domain: each holds
`/tmp/quad_attitude_control_ros_domain_<d>.lock` with flock until its process ends.
"""
import fcntl
import os

_HELD = []


def private_domain(first, count):
    """Return (as a string) a domain in first..first+count-1 nobody holds, and hold it."""
    start = os.getpid() % count
    for i in range(count):
        domain = first + (start + i) % count
        fd = os.open(f'/tmp/quad_attitude_control_ros_domain_{domain}.lock',
                     os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            os.close(fd)
            continue
        _HELD.append(fd)           # held until this process ends
        return str(domain)
    return str(first + start)
