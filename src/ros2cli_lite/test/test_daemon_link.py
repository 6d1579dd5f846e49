"""
The daemon's identity: one per ROS domain and discovery setting (pure: no daemon, no node).

GIVEN two environments WHEN they differ in any variable that decides the DDS graph THEN their
daemon keys, and so their sockets and locks, differ; the same environment gives the same key.
"""
import os

from ros2cli_lite import daemon_link

BASE = {'ROS_DOMAIN_ID': '23', 'ROS_AUTOMATIC_DISCOVERY_RANGE': 'LOCALHOST'}


def test_same_environment_same_daemon():
    assert daemon_link.daemon_key(dict(BASE)) == daemon_link.daemon_key(dict(BASE))
    assert daemon_link.daemon_key({}) == daemon_link.daemon_key({'ROS_DOMAIN_ID': '0'})


def test_every_discovery_variable_is_part_of_the_key():
    keys = {daemon_link.daemon_key(BASE)}
    for name in daemon_link.KEY_VARIABLES:
        keys.add(daemon_link.daemon_key(dict(BASE, **{name: BASE.get(name, '') + '7'})))
    assert len(keys) == 1 + len(daemon_link.KEY_VARIABLES)
    other = daemon_link.daemon_key(dict(BASE, ROS_DOMAIN_ID='24'))
    assert daemon_link.paths(other) != daemon_link.paths(daemon_link.daemon_key(BASE))


def test_socket_path_fits_and_folder_is_private():
    sock_path, lock_path = daemon_link.paths(daemon_link.daemon_key(BASE))
    assert len(sock_path.encode()) < 108, 'AF_UNIX paths are limited to 107 bytes'
    assert os.path.dirname(sock_path) == os.path.dirname(lock_path)
    assert os.stat(os.path.dirname(sock_path)).st_mode & 0o077 == 0


def test_no_daemon_means_no_record(tmp_path):
    assert daemon_link.lock_holder(str(tmp_path / 'none.lock')) is None
    free = tmp_path / 'free.lock'
    free.write_text('{"pid": 1, "key": "k"}')
    assert daemon_link.lock_holder(str(free)) is None, 'an unlocked file is a dead daemon'
