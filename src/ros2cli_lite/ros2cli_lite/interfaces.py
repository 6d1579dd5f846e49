"""
Interface types by name, and message <-> YAML conversion as ros2cli prints and reads them.

Types are resolved from the installed Python packages (`geometry_msgs/msg/Vector3Stamped` ->
`geometry_msgs.msg.Vector3Stamped`). The conversions follow the behaviour of rosidl_runtime_py
(`message_to_yaml`, `set_message_fields`), which is not installable here.
"""
import array
from collections import OrderedDict
import importlib
import sys

import numpy
from ros2cli_lite.errors import CliError  # noqa: F401 (its home before errors.py)
import yaml


def get_interface(type_name, kind):
    """Return the Python class of `type_name` ('pkg/kind/Name' or 'pkg/Name'); kind 'msg'|'srv'."""
    parts = type_name.split('/')
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or parts[1] != kind or not all(parts):
        raise ValueError(type_name)
    module = importlib.import_module(f'{parts[0]}.{parts[1]}')
    return getattr(module, parts[2])


def get_message(type_name):
    """Return the message class named `type_name`, or raise CliError as ros2cli words it."""
    try:
        return get_interface(type_name, 'msg')
    except (AttributeError, ModuleNotFoundError, ValueError):
        raise CliError('The passed message type is invalid')


def get_service(type_name):
    """Return the service class named `type_name`, or raise CliError as ros2cli words it."""
    try:
        srv = get_interface(type_name, 'srv')
    except (AttributeError, ModuleNotFoundError, ValueError):
        raise CliError('The passed service type is invalid')
    if not hasattr(srv, 'Request') or not hasattr(srv, 'Response'):
        raise CliError('The passed type is not a service')
    return srv


def _is_message(value):
    return hasattr(value, 'get_fields_and_field_types')


def _convert(value, truncate_length):
    if isinstance(value, (numpy.ndarray, array.array)):
        value = value.tolist()
    if isinstance(value, bytes):
        text = ''.join(chr(c) for c in value)
        return _truncate_text(text, truncate_length)
    if isinstance(value, str):
        return _truncate_text(value, truncate_length)
    if isinstance(value, (list, tuple)):
        cut = truncate_length is not None and len(value) > truncate_length
        items = [_convert(v, truncate_length) for v in (value[:truncate_length] if cut else value)]
        return items + ['...'] if cut else items
    if _is_message(value):
        return message_to_ordereddict(value, truncate_length)
    if isinstance(value, numpy.generic):
        return value.item()
    return value


def _truncate_text(text, truncate_length):
    if truncate_length is not None and len(text) > truncate_length:
        return text[:truncate_length] + '...'
    return text


def message_to_ordereddict(msg, truncate_length=None):
    """Return the fields of `msg` in .msg order, nested messages and arrays made plain."""
    return OrderedDict(
        (name, _convert(getattr(msg, name), truncate_length))
        for name in msg.get_fields_and_field_types())


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(
    OrderedDict, lambda dumper, data: dumper.represent_mapping(
        'tag:yaml.org,2002:map', data.items()))


def message_to_yaml(msg, truncate_length=None, flow_style=False):
    """Return `msg` as the YAML block `ros2 topic echo` prints (without the `---`)."""
    return yaml.dump(
        message_to_ordereddict(msg, truncate_length), Dumper=_Dumper, allow_unicode=True,
        width=sys.maxsize, default_flow_style=flow_style)


def _type_id(value):
    cls = type(value)
    return f"{cls.__module__.split('.')[0]}/{cls.__name__}"


def _element_class(msg, field_name):
    """Return the message class of the elements of a sequence/array field, or None."""
    field_type = msg.get_fields_and_field_types()[field_name]
    base = field_type
    if base.startswith('sequence<'):
        base = base[len('sequence<'):].rstrip('>').split(',')[0]
    base = base.split('[')[0]
    if '/' not in base:
        return None
    pkg, name = base.split('/')
    return getattr(importlib.import_module(f'{pkg}.msg'), name)


def set_message_fields(msg, values, stamp_setters=None):
    """
    Fill `msg` from the dict `values` (parsed YAML), recursively.

    A `std_msgs/Header` given as 'auto' and a `builtin_interfaces/Time` given as 'now' are not
    set here: a setter taking a Time message is appended to `stamp_setters` instead, so the
    caller stamps each message when it sends it (as `ros2 topic pub` does).
    """
    if not isinstance(values, dict):
        raise TypeError(f'Value "{values}" is invalid, expected a dictionary')
    fields = msg.get_fields_and_field_types()
    for name, given in values.items():
        if name not in fields:
            raise AttributeError(f"'{type(msg).__name__}' object has no attribute '{name}'")
        current = getattr(msg, name)
        if stamp_setters is not None and _defer_stamp(msg, name, current, given, stamp_setters):
            continue
        setattr(msg, name, _field_value(msg, name, current, given, stamp_setters))


def _defer_stamp(msg, name, current, given, stamp_setters):
    if _type_id(current) == 'std_msgs/Header' and given == 'auto':
        stamp_setters.append(lambda stamp, header=current: setattr(header, 'stamp', stamp))
        return True
    if _type_id(current) == 'builtin_interfaces/Time' and given == 'now':
        stamp_setters.append(lambda stamp, owner=msg, field=name: setattr(owner, field, stamp))
        return True
    return False


def _field_value(msg, name, current, given, stamp_setters):
    if isinstance(current, numpy.ndarray):
        return numpy.array(given, dtype=current.dtype)
    if isinstance(current, array.array):
        return array.array(current.typecode, given)
    if _is_message(current):
        value = type(current)()
        set_message_fields(value, given, stamp_setters)
        return value
    if isinstance(current, list):
        element_class = _element_class(msg, name)
        if element_class is None:
            return list(given)
        items = []
        for item in given:
            element = element_class()
            set_message_fields(element, item, stamp_setters)
            items.append(element)
        return items
    if type(given) is type(current):
        return given
    return type(current)(given)
