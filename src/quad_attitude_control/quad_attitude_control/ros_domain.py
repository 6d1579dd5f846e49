"""
A ROS domain of its own for a run on a shared machine: one lock file per domain.

The integration tests (test/conftest.py) and the HIL/FIL runner (quad_experiments.hil) take a
domain with `private_domain`, so two sessions never put their nodes in one domain: each holds
`/tmp/quad_attitude_control_ros_domain_<d>.lock` with flock until its process ends.

`loopback_transport` is scripts/env.sh's transport for a process started without it: UDP on
127.0.0.1 only, no shared memory (docs/ros_interface.md, "Transport").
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


def loopback_transport(environ=None, force=False):
    """
    Set the project's DDS transport in `environ` (os.environ) unless the caller chose one.

    ROS_AUTOMATIC_DISCOVERY_RANGE=SYSTEM_DEFAULT leaves the transports to Fast DDS, and
    FASTRTPS_DEFAULT_PROFILES_FILE names config/fastdds/loopback_udp.xml (UDPv4 on 127.0.0.1
    only, no shared memory). A range or a profile file already set is kept, unless `force`
    (the integration tests, which check the transport). Return the profile's path.
    """
    from quad_attitude_control.paths import config_dir
    environ = os.environ if environ is None else environ
    profile = str(config_dir() / 'fastdds' / 'loopback_udp.xml')
    chosen = ('ROS_AUTOMATIC_DISCOVERY_RANGE' in environ
              or 'FASTRTPS_DEFAULT_PROFILES_FILE' in environ)
    if force or not chosen:
        environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'SYSTEM_DEFAULT'
        environ['FASTRTPS_DEFAULT_PROFILES_FILE'] = profile
    return profile
