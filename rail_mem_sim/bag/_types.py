"""Message types: the ``rail_mem_sim_msgs`` definitions from ``msg_defs/`` and the Jazzy store."""
from __future__ import annotations

import functools
from pathlib import Path

from rosbags.typesys import Stores, get_typestore, get_types_from_msg
from rosbags.typesys.store import Typestore

from rail_mem_sim.bag._errors import BagError
from rail_mem_sim.paths import share_candidates

MSG_PACKAGE = 'rail_mem_sim_msgs'
#: Separator between a type's definition and its dependencies in a ``ros2msg`` schema.
DEFINITION_SEPARATOR = '=' * 80


def msg_defs_dirs() -> list[Path]:
    """Folders that may hold the ``.msg`` files: the checkout, then the installed shares."""
    return share_candidates('msg_defs', 'msg')


@functools.lru_cache(maxsize=1)
def custom_definitions() -> dict[str, str]:
    """``{'rail_mem_sim_msgs/msg/Name': text of Name.msg}`` from the first folder that has them."""
    for folder in msg_defs_dirs():
        files = sorted(folder.glob('*.msg'))
        if files:
            return {f'{MSG_PACKAGE}/msg/{f.stem}': f.read_text(encoding='utf-8') for f in files}
    raise BagError('the rail_mem_sim_msgs .msg files were not found in any of: '
                   + ', '.join(map(str, msg_defs_dirs())))


@functools.lru_cache(maxsize=1)
def typestore() -> Typestore:
    """The ROS 2 Jazzy typestore with the ``rail_mem_sim_msgs`` types registered."""
    store = get_typestore(Stores.ROS2_JAZZY)
    for name, text in custom_definitions().items():
        store.register(get_types_from_msg(text, name))
    return store


def message_definition(msgtype: str) -> tuple[str, str]:
    """``(ros2msg schema text, RIHS01 hash)`` of a type.

    For the project's types the schema starts with the ``.msg`` file as written (comments
    included), followed by the dependencies that the typestore generates.
    """
    store = typestore()
    if msgtype not in store.fielddefs:
        raise BagError(f'message type {msgtype} is unknown: neither in msg_defs/ nor in the '
                       f'ROS 2 Jazzy standard types')
    generated, _ = store.generate_msgdef(msgtype, ros_version=2)
    own = custom_definitions().get(msgtype)
    if own is not None:
        _, _, dependencies = generated.partition(DEFINITION_SEPARATOR + '\n')
        generated = own.rstrip('\n') + '\n' + (
            DEFINITION_SEPARATOR + '\n' + dependencies if dependencies else '')
    return generated, store.hash_rihs01(msgtype)


def schema_store(text: str, msgtype: str, store: Typestore | None = None) -> Typestore:
    """A typestore (``store`` or a new empty one) that knows ``msgtype`` from its schema text."""
    store = get_typestore(Stores.EMPTY) if store is None else store
    store.register(get_types_from_msg(text, msgtype))
    return store
