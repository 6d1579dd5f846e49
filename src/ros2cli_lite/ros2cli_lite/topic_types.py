"""
The type of a topic, found in the graph: shared by `ros2 topic echo` and `ros2 topic hz`.

Below the verbs: it imports nothing of theirs, so imports run one way (topic -> topic_echo,
topic_hz -> topic_types -> graph, interfaces).
"""
from ros2cli_lite.interfaces import CliError


def wait_for_topic_type(cli, topic_name, timeout_s):
    """
    Return the one type of `topic_name` once it has a publisher (None after `timeout_s` [s]).

    Raises CliError if the topic carries more than one type.
    """
    full = cli.expand_topic(topic_name)

    def types():
        if not cli.node.get_publishers_info_by_topic(full):
            return None
        return dict(cli.node.get_topic_names_and_types()).get(full)

    if not cli.wait_until(lambda: types() is not None, timeout_s):
        return None
    found = types()
    if len(found) > 1:
        raise CliError(
            f"Cannot echo topic '{topic_name}', as it contains more than one type: "
            f"[{', '.join(found)}]")
    return found[0]
