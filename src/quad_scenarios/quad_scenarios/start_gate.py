"""
When setpoint_player may send its schedule: the readers it waits for, and what it says meanwhile.

Pure (no rclpy): the player passes what the ROS graph shows, the readers as the fully
qualified names of the nodes that own them ('/stand2/attitude_controller'). Their QoS is not
judged here: the graph reports a remote reader's deadline and liveliness lease so that rclpy's
qos_check_compatible calls the controller's plain reliable reader incompatible, while the
writer (reliable, transient local) matches any reader that asks for neither. Whether the writer
matched a reader is the writer's own count.
"""

UNKNOWN_NODE = '_NODE_NAME_UNKNOWN_'
"""The name the graph gives a reader until its node's discovery info arrives (rmw)."""


def node_list(value):
    """
    Return the node names a `wait_for_nodes` value lists.

    A list of names, or one string of names separated by commas or spaces; '' or [] lists none
    (rclpy gives `-p wait_for_nodes:=[]` as None).
    """
    if value is None:
        return []
    items = value.replace(',', ' ').split() if isinstance(value, str) else value
    return [str(n).strip() for n in items if str(n).strip()]


def resolve(name, namespace):
    """Return the fully qualified node name: `name` if absolute, else inside `namespace`."""
    if name.startswith('/'):
        return '/' + name.strip('/')
    return namespace.rstrip('/') + '/' + name.strip('/')


def qualified(node_name, node_namespace):
    """Return the fully qualified name of a node from its name and namespace."""
    return node_namespace.rstrip('/') + '/' + node_name


def waiting_for(topic, wanted, readers, matched, min_matched):
    """
    Return what the start still waits for ('' when nothing), one line.

    topic: the setpoint topic (for the line); wanted: fully qualified node names that must own
    a reader; readers: the owners of the graph's readers; matched: the readers the player's
    writer has matched; min_matched: `wait_for_subscribers`. A wanted reader seen in the graph
    counts only once the writer has matched every reader seen (the graph and the writer learn
    of a reader from the same discovery, not at the same instant).
    """
    missing = [n for n in wanted if n not in readers]
    parts = [f'a reader of {topic} from {n}' for n in missing]
    need = max(min_matched, len(readers) if wanted and not missing else 0)
    if matched < need and (not missing or min_matched > len(wanted)):
        parts.append(f'{need} matched reader{"s" * (need != 1)} of {topic} ({matched} so far)')
    return '; '.join(parts)


def readers_line(readers, matched):
    """Return the readers in the graph for a log line, e.g. '2 matched (/a, /b)'."""
    names = sorted(node if not node.endswith('/' + UNKNOWN_NODE) else 'a node not yet named'
                   for node in readers)
    return f'{matched} matched' + (f' ({", ".join(names)})' if names else '')
