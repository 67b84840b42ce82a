"""Bags written by `reporter.recording`, read back with rosbags and with independent readers.

No ROS graph is started: messages are made and (for checking) decoded with rclpy's
serialization, which needs no context.
"""

from __future__ import annotations

import functools
import json
import pathlib
import sqlite3

import numpy as np
import pytest
import yaml
from action_msgs.msg import GoalInfo, GoalStatus, GoalStatusArray
from action_msgs.srv import CancelGoal
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import String

from sarathi_core.framework.errors import ErrorCode
from sarathi_core.reporter.definitions import DefinitionError, MessageDefinitions, field_types, split_type_name
from sarathi_core.reporter.recording import (
    STARTED_KEY,
    Bag,
    BagFormat,
    QosSettings,
    Recording,
    RecordingError,
    check_writable,
    new_bag_path,
    rosbags_types,
)
from sarathi_msgs.action import GotoPosition
from sarathi_msgs.msg import ComponentStatus, KeyPoint, Report, SceneObject
from sarathi_msgs.srv import SetScene

DEFINITIONS = MessageDefinitions()
EVENT = "sarathi_msgs/action/GotoPosition_SendGoal_Event"
T0_NS = 1_700_000_000_000_000_000


@functools.cache
def own_typestore(type_name: str):
    """A rosbags typestore of `type_name` from our own definition of it."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.EMPTY)
    store.register(rosbags_types(DEFINITIONS.definition(type_name).text, type_name))
    return store


def exact_cdr(message, type_name: str) -> bytes:
    """`message` serialized by rclpy, without the slack rclpy leaves after the data: DDS sends the
    exact size, and rosbags refuses more than 3 bytes of padding. The size is what rosbags'
    decoder consumes (from our own definition: a wrong definition fails the checks after)."""
    store = own_typestore(type_name)
    data = serialize_message(message)
    msgdef = store.get_msgdef(type_name)
    _decoded, end = msgdef.deserialize_cdr_le(data[4:], 0, msgdef.cls, store)
    return data[: 4 + end]


def goal_event(positions) -> GotoPosition.Impl.SendGoalService.Event:
    request = GotoPosition.Impl.SendGoalService.Request()
    request.goal_id.uuid = np.arange(16, dtype=np.uint8)
    request.goal.target.type = KeyPoint.JOINT
    request.goal.target.positions = [float(v) for v in positions]
    request.goal.timeout = 30.0
    event = GotoPosition.Impl.SendGoalService.Event(request=[request])
    event.info.event_type = event.info.REQUEST_RECEIVED
    event.info.stamp.sec = 1700000000
    return event


def scene_call() -> SetScene.Event:
    request = SetScene.Request(mode=SetScene.Request.ADD, file_path="appendix_b.iv")
    request.objects = [SceneObject(id="crate")]
    event = SetScene.Event(request=[request])
    event.info.event_type = event.info.REQUEST_RECEIVED
    event.info.client_gid = np.full(16, 3, dtype=np.uint8)
    return event


def cancel_call() -> CancelGoal.Event:
    request = CancelGoal.Request(goal_info=GoalInfo())
    request.goal_info.goal_id.uuid = np.full(16, 7, dtype=np.uint8)
    response = CancelGoal.Response(return_code=CancelGoal.Response.ERROR_NONE, goals_canceling=[request.goal_info])
    event = CancelGoal.Event(request=[request], response=[response])
    event.info.event_type = event.info.RESPONSE_SENT
    event.info.sequence_number = 4
    return event


def goal_status() -> GoalStatusArray:
    status = GoalStatus(goal_info=GoalInfo(), status=GoalStatus.STATUS_EXECUTING)
    status.goal_info.goal_id.uuid = np.arange(16, dtype=np.uint8)
    status.goal_info.stamp.sec = 1700000001
    return GoalStatusArray(status_list=[status])


def feedback(remaining: float) -> GotoPosition.Impl.FeedbackMessage:
    message = GotoPosition.Impl.FeedbackMessage()
    message.goal_id.uuid = np.arange(16, dtype=np.uint8)
    message.feedback.actual = JointState(name=["a1"], position=[0.4])
    message.feedback.remaining_distance = remaining
    return message


def report() -> Report:
    msg = Report(active_goal_id="g-1", progress=0.25)
    msg.components = [
        ComponentStatus(name="robot", node="/sarathi/robot", plugin="kuka_kr5_sdh"),
        ComponentStatus(name="path_planner", node="/sarathi/path_planner"),
    ]
    msg.robot_state = JointState(name=["a1", "a2"], position=[0.1, -0.2])
    return msg


#: topic -> (type, messages)
CONTENT = {
    "/joint_states": (
        "sensor_msgs/msg/JointState",
        [JointState(name=["a1", "a2"], position=[0.01 * i, -0.02 * i]) for i in range(25)],
    ),
    "/sarathi/report": ("sarathi_msgs/msg/Report", [report(), report()]),
    "/robot_description": ("std_msgs/msg/String", [String(data="<robot name='r'/>")]),
    "/sarathi/goto_position/_action/send_goal/_service_event": (EVENT, [goal_event([0.5, -1.2, 1.8, 0.3, 0.8, -0.4])]),
    "/sarathi/set_scene/_service_event": ("sarathi_msgs/srv/SetScene_Event", [scene_call()]),
    "/sarathi/goto_position/_action/cancel_goal/_service_event": ("action_msgs/srv/CancelGoal_Event", [cancel_call()]),
    "/sarathi/goto_position/_action/status": ("action_msgs/msg/GoalStatusArray", [goal_status()]),
    "/sarathi/goto_position/_action/feedback": (
        "sarathi_msgs/action/GotoPosition_FeedbackMessage",
        [feedback(0.5), feedback(0.25)],
    ),
}
#: the types stored as ros2idl (a service's or an action's, or a message using char); the rest ros2msg
IDL_TYPES = {
    EVENT,
    "sarathi_msgs/srv/SetScene_Event",
    "action_msgs/srv/CancelGoal_Event",
    "sarathi_msgs/action/GotoPosition_FeedbackMessage",
}
QOS = {
    "/robot_description": [QosSettings(reliable=True, transient_local=True, depth=1)],
    "/joint_states": [QosSettings(reliable=True, depth=50)],
}


def write_bag(path: pathlib.Path, bag_format: str) -> dict[str, list[tuple[int, bytes]]]:
    """Write CONTENT, the topics interleaved at 4 ms; topic -> [(stamp_ns, data)]."""
    written: dict[str, list[tuple[int, bytes]]] = {t: [] for t in CONTENT}
    with Recording(path, bag_format, custom_data={"why": "test"}) as recording:
        for topic, (type_name, _messages) in CONTENT.items():
            recording.add_topic(topic, type_name, QOS.get(topic, ()))
        stamp = T0_NS
        for i in range(max(len(m) for _t, m in CONTENT.values())):
            for topic, (type_name, messages) in CONTENT.items():
                if i < len(messages):
                    data = exact_cdr(messages[i], type_name)
                    recording.write(topic, data, stamp)
                    written[topic].append((stamp, data))
                    stamp += 4_000_000
    return written


def check_with_rosbags(path: pathlib.Path, written: dict) -> None:
    """rosbags' reader, decoding with only the definitions the bag holds."""
    with Bag(path) as bag:
        topics = bag.topics
        assert {t: info.type_name for t, info in topics.items()} == {t: c[0] for t, c in CONTENT.items()}
        assert {t: info.message_count for t, info in topics.items()} == {t: len(c[1]) for t, c in CONTENT.items()}
        assert topics["/robot_description"].qos == (QosSettings(True, True, 1),)
        assert bag.custom_data["why"] == "test" and int(bag.custom_data[STARTED_KEY]) > 0
        store = bag.typestore()
        read = list(bag.messages())
        assert [s for _t, s, _d in read] == sorted(s for m in written.values() for s, _d in m)  # in time order
        by_topic: dict[str, list] = {}
        for topic, _stamp, data in read:
            by_topic.setdefault(topic, []).append(store.deserialize_cdr(data, topics[topic].type_name))
        assert [list(m.position) for m in by_topic["/joint_states"]] == [
            pytest.approx([0.01 * i, -0.02 * i]) for i in range(25)
        ]
        first = by_topic["/sarathi/report"][0]
        assert [c.name for c in first.components] == ["robot", "path_planner"]
        assert first.components[0].plugin == "kuka_kr5_sdh" and first.progress == 0.25
        assert first.robot_state.name == ["a1", "a2"]
        event = by_topic["/sarathi/goto_position/_action/send_goal/_service_event"][0]
        assert event.info.event_type == 1 and list(event.request[0].goal_id.uuid) == list(range(16))
        assert list(event.request[0].goal.target.positions) == [0.5, -1.2, 1.8, 0.3, 0.8, -0.4]
        assert event.request[0].goal.timeout == 30.0 and len(event.response) == 0
        assert by_topic["/robot_description"][0].data == "<robot name='r'/>"
        call = by_topic["/sarathi/set_scene/_service_event"][0]
        assert call.request[0].file_path == "appendix_b.iv" and call.request[0].objects[0].id == "crate"
        assert list(call.info.client_gid) == [3] * 16
        assert list(bag.messages(["/robot_description"]))[0][2] == written["/robot_description"][0][1]


def check_metadata(path: pathlib.Path, storage: str) -> None:
    info = yaml.safe_load((path / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert info["version"] == 9 and info["storage_identifier"] == storage
    assert info["message_count"] == sum(len(c[1]) for c in CONTENT.values())
    files = info["relative_file_paths"]
    assert len(files) == 1 and (path / files[0]).is_file()
    topics = {t["topic_metadata"]["name"]: t for t in info["topics_with_message_count"]}
    assert set(topics) == set(CONTENT)
    report_hash = json.loads(pathlib.Path(_share("sarathi_msgs", "msg/Report.json")).read_text())["type_hashes"][0]
    assert topics["/sarathi/report"]["topic_metadata"]["type_description_hash"] == report_hash["hash_string"]
    assert topics["/joint_states"]["topic_metadata"]["serialization_format"] == "cdr"


def _share(package: str, relative: str) -> str:
    for prefix in DEFINITIONS._prefixes:  # noqa: SLF001 (the same search path)
        candidate = prefix / "share" / package / relative
        if candidate.is_file():
            return str(candidate)
    raise FileNotFoundError(relative)


def test_mcap_bag_is_read_back_by_rosbags_and_by_the_mcap_library(tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    path = tmp_path / "run"
    written = write_bag(path, "mcap")
    check_metadata(path, "mcap")
    check_with_rosbags(path, written)

    with open(next(path.glob("*.mcap")), "rb") as stream:  # the mcap library, independently
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        schemas = {s.name: s for s in summary.schemas.values()}
        assert set(schemas) == {c[0] for c in CONTENT.values()}
        assert {n: s.encoding for n, s in schemas.items()} == {
            n: "ros2idl" if n in IDL_TYPES else "ros2msg" for n in schemas
        }
        assert all(s.data == DEFINITIONS.definition(n).text.encode() for n, s in schemas.items())
        report_schema = schemas["sarathi_msgs/msg/Report"].data.decode()
        assert "MSG: sarathi_msgs/ComponentStatus" in report_schema and "MSG: sensor_msgs/JointState" in report_schema
        assert "IDL: sarathi_msgs/action/GotoPosition" in schemas[EVENT].data.decode()
        channels = {c.topic: c for c in summary.channels.values()}
        assert "offered_qos_profiles" in channels["/robot_description"].metadata
        assert {channels[t].id: n for t, n in ((t, len(c[1])) for t, c in CONTENT.items())} == dict(
            summary.statistics.channel_message_counts
        )
        decoded: dict[str, list] = {}
        for schema, channel, message in reader.iter_messages(log_time_order=True):
            assert message.log_time == message.publish_time
            raw = message.data
            if schema.encoding == "ros2idl":  # mcap_ros2 decodes ros2msg only: rclpy decodes these
                cls = type(CONTENT[channel.topic][1][0])
                decoded.setdefault(channel.topic, []).append(deserialize_message(raw, cls))
            else:
                decoded.setdefault(channel.topic, []).append(
                    DecoderFactory().decoder_for(channel.message_encoding, schema)(raw)
                )
    assert [list(m.position) for m in decoded["/joint_states"]] == [
        pytest.approx([0.01 * i, -0.02 * i]) for i in range(25)
    ]
    assert [c.plugin for c in decoded["/sarathi/report"][1].components] == ["kuka_kr5_sdh", ""]
    assert decoded["/robot_description"][0].data == "<robot name='r'/>"
    assert list(
        decoded["/sarathi/goto_position/_action/send_goal/_service_event"][0].request[0].goal.target.positions
    ) == [0.5, -1.2, 1.8, 0.3, 0.8, -0.4]
    status = decoded["/sarathi/goto_position/_action/status"][0].status_list[0]
    assert status.status == GoalStatus.STATUS_EXECUTING and list(status.goal_info.goal_id.uuid) == list(range(16))


def test_sqlite3_bag_is_read_back_by_rosbags_and_by_sqlite(tmp_path):
    path = tmp_path / "run"
    written = write_bag(path, "sqlite3")
    check_metadata(path, "sqlite3")
    check_with_rosbags(path, written)
    with Bag(path) as bag:
        assert bag.format == BagFormat.SQLITE3

    database = sqlite3.connect(next(path.glob("*.db3")))  # rosbag2's schema, read with SQL
    topics = {
        name: (tid, type_name, fmt, qos)
        for tid, name, type_name, fmt, qos in database.execute(
            "SELECT id, name, type, serialization_format, offered_qos_profiles FROM topics"
        )
    }
    assert {n: t[1] for n, t in topics.items()} == {t: c[0] for t, c in CONTENT.items()}
    assert "transient_local" in topics["/robot_description"][3]
    definitions = dict(database.execute("SELECT topic_type, encoding FROM message_definitions"))
    assert definitions == {c[0]: "ros2idl" if c[0] in IDL_TYPES else "ros2msg" for c in CONTENT.values()}
    text = database.execute(
        "SELECT encoded_message_definition FROM message_definitions WHERE topic_type = ?", ("sarathi_msgs/msg/Report",)
    ).fetchone()[0]
    assert text == DEFINITIONS.definition("sarathi_msgs/msg/Report").text
    ids = {t[0]: (n, type(CONTENT[n][1][0])) for n, t in topics.items()}
    rows = database.execute("SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp").fetchall()
    assert len(rows) == sum(len(c[1]) for c in CONTENT.values())
    for topic_id, stamp, data in rows:
        topic, cls = ids[topic_id]
        assert (stamp, data) in written[topic]
        msg = deserialize_message(data, cls)
        assert msg == CONTENT[topic][1][[s for s, _d in written[topic]].index(stamp)]
    database.close()


@pytest.mark.parametrize("bag_format", ["mcap", "sqlite3"])
def test_bags_describe_themselves_to_rosbags_anyreader(tmp_path, bag_format):
    """rosbags' AnyReader, given no typestore, builds its types from what the bag holds, checks
    each against the type hash stored with it and decodes every message."""
    from rosbags.highlevel import AnyReader

    path = tmp_path / "run"
    write_bag(path, bag_format)
    decoded: dict[str, list] = {}
    with AnyReader([path]) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == {t: c[0] for t, c in CONTENT.items()}
        for connection, _stamp, raw in reader.messages():
            decoded.setdefault(connection.topic, []).append(reader.deserialize(raw, connection.msgtype))
    assert {t: len(m) for t, m in decoded.items()} == {t: len(c[1]) for t, c in CONTENT.items()}
    assert [list(m.position) for m in decoded["/joint_states"]] == [
        pytest.approx([0.01 * i, -0.02 * i]) for i in range(25)
    ]
    assert decoded["/sarathi/report"][0].components[0].plugin == "kuka_kr5_sdh"
    assert decoded["/robot_description"][0].data == "<robot name='r'/>"
    goal = decoded["/sarathi/goto_position/_action/send_goal/_service_event"][0]
    assert list(goal.request[0].goal.target.positions) == [0.5, -1.2, 1.8, 0.3, 0.8, -0.4]
    assert list(goal.request[0].goal_id.uuid) == list(range(16)) and len(goal.response) == 0
    assert decoded["/sarathi/set_scene/_service_event"][0].request[0].objects[0].id == "crate"
    cancel = decoded["/sarathi/goto_position/_action/cancel_goal/_service_event"][0]
    assert cancel.info.event_type == 2 and cancel.info.sequence_number == 4
    assert list(cancel.response[0].goals_canceling[0].goal_id.uuid) == [7] * 16
    status = decoded["/sarathi/goto_position/_action/status"][0].status_list[0]
    assert status.status == GoalStatus.STATUS_EXECUTING and status.goal_info.stamp.sec == 1700000001
    assert [m.feedback.remaining_distance for m in decoded["/sarathi/goto_position/_action/feedback"]] == [0.5, 0.25]


def test_bags_of_earlier_versions_are_still_read(tmp_path):
    """Sarathi stored service types as ros2msg once, which rosbags files under pkg/srv/msg/: the
    project's own reader (demo plots) puts them back under their names."""
    from sarathi_core.reporter.definitions import Definition

    separator = "=" * 80 + "\n"
    request, response = pathlib.Path(_share("sarathi_msgs", "srv/SetScene.srv")).read_text().split("\n---\n")
    old_text = (
        "service_msgs/ServiceEventInfo info\nsarathi_msgs/SetScene_Request[<=1] request\n"
        f"sarathi_msgs/SetScene_Response[<=1] response\n{separator}MSG: sarathi_msgs/SetScene_Request\n"
        f"{request.strip()}\n{separator}MSG: sarathi_msgs/SetScene_Response\n{response.strip()}\n"
    )
    for used in ("service_msgs/msg/ServiceEventInfo", "sarathi_msgs/msg/SceneObject", "sarathi_msgs/msg/ErrorCode"):
        old_text += f"{separator}MSG: {used.replace('/msg/', '/')}\n" + DEFINITIONS._msg_text(used)  # noqa: SLF001

    class Old:
        def definition(self, type_name: str) -> Definition:
            return Definition(type_name, old_text, DEFINITIONS.type_hash(type_name))

    with Recording(tmp_path / "old", definitions=Old()) as recording:
        recording.add_topic("/sarathi/set_scene/_service_event", "sarathi_msgs/srv/SetScene_Event")
        recording.write(
            "/sarathi/set_scene/_service_event", exact_cdr(scene_call(), "sarathi_msgs/srv/SetScene_Event"), T0_NS
        )
    with Bag(tmp_path / "old") as bag:
        ((_topic, _stamp, raw),) = bag.messages()
        event = bag.typestore().deserialize_cdr(raw, "sarathi_msgs/srv/SetScene_Event")
    assert event.request[0].file_path == "appendix_b.iv" and event.request[0].objects[0].id == "crate"


@pytest.mark.parametrize("package", ["sarathi_msgs", "action_msgs", "service_msgs", "std_srvs"])
def test_rosbags_hashes_every_definition_as_rosidl_does(package):
    """What AnyReader checks on opening a bag, for every type of the interfaces Sarathi records."""
    from rosbags.typesys import Stores, get_typestore

    names = set()
    for description in pathlib.Path(_share(package, "package.xml")).parent.glob("*/*.json"):
        names |= {
            h["type_name"]
            for h in json.loads(description.read_text())["type_hashes"]
            if h["type_name"].startswith(f"{package}/")
        }
    checked, parsed = 0, {}
    for type_name in sorted(names):
        if "/msg/" not in type_name and not type_name.endswith(
            ("_Request", "_Response", "_Event", "_Goal", "_Result", "_Feedback", "_FeedbackMessage")
        ):
            continue  # a service or action, not a type of messages
        definition = DEFINITIONS.definition(type_name)
        store = get_typestore(Stores.EMPTY)
        store.register(rosbags_types(definition.text, type_name, parsed))
        assert store.hash_rihs01(type_name) == definition.rihs01, type_name
        checked += 1
    assert checked


def test_definitions_are_complete_and_hashed_as_rosidl_does():
    event = DEFINITIONS.definition(EVENT)
    assert event.encoding == "ros2idl" and "#include" not in event.text
    before, own, *used = event.text.split("=" * 80 + "\n")
    assert before == "" and own.startswith(f"IDL: {EVENT}\n")
    for line in (
        "struct GotoPosition_SendGoal_Event {",
        "service_msgs::msg::ServiceEventInfo info;",
        "sequence<sarathi_msgs::action::GotoPosition_SendGoal_Request, 1> request;",
        "sequence<sarathi_msgs::action::GotoPosition_SendGoal_Response, 1> response;",
        "struct GotoPosition_SendGoal_Request {",
        "sarathi_msgs::action::GotoPosition_Goal goal;",
        "struct GotoPosition_SendGoal_Response {",
        "builtin_interfaces::msg::Time stamp;",
    ):
        assert line in {text.strip() for text in own.splitlines()}, line
    names = [block.splitlines()[0] for block in used]
    assert len(names) == len(set(names))  # each used file once
    for needed in (
        "service_msgs/msg/ServiceEventInfo",
        "sarathi_msgs/action/GotoPosition",
        "sarathi_msgs/msg/KeyPoint",
        "geometry_msgs/msg/PoseStamped",
        "unique_identifier_msgs/msg/UUID",
        "builtin_interfaces/msg/Time",
    ):
        assert f"IDL: {needed}" in names
    hashes = json.loads(pathlib.Path(_share("sarathi_msgs", "action/GotoPosition.json")).read_text())["type_hashes"]
    assert event.rihs01 == next(h["hash_string"] for h in hashes if h["type_name"] == EVENT)
    feedback = DEFINITIONS.definition("sarathi_msgs/action/GotoPosition_FeedbackMessage").text
    assert (
        "unique_identifier_msgs::msg::UUID goal_id;\n      sarathi_msgs::action::GotoPosition_Feedback feedback;"
        in feedback
    )
    request = DEFINITIONS.definition("sarathi_msgs/srv/SetScene_Request").text  # the .srv's .idl, as rosidl wrote it
    assert request.startswith("=" * 80 + "\nIDL: sarathi_msgs/srv/SetScene\n") and "const uint8 REPLACE = 0;" in request
    report = DEFINITIONS.definition("sarathi_msgs/msg/Report")  # messages: ros2msg, as rosbag2
    assert report.encoding == "ros2msg" and report.text.startswith(
        pathlib.Path(_share("sarathi_msgs", "msg/Report.msg")).read_text().rstrip("\n") + "\n" + "=" * 80 + "\nMSG: "
    )
    # a message of char fields is IDL: rosbags' ros2msg parser takes char for a type of its own, rosidl for uint8
    assert DEFINITIONS.definition("service_msgs/msg/ServiceEventInfo").encoding == "ros2idl"
    assert DEFINITIONS.definition("std_srvs/srv/Trigger_Event").rihs01.startswith("RIHS01_")
    assert field_types("uint8 X=1\nKeyPoint[] k  # c\nstd_msgs/Header h\nstring<=5[] s\n", "pkg") == [
        "pkg/msg/KeyPoint",
        "std_msgs/msg/Header",
    ]
    assert split_type_name("std_msgs/String") == ("std_msgs", "msg", "String")
    with pytest.raises(DefinitionError):
        split_type_name("not_a_type")
    with pytest.raises(DefinitionError, match="no msg/Nothing.msg"):
        DEFINITIONS.definition("sarathi_msgs/msg/Nothing")
    with pytest.raises(DefinitionError):
        DEFINITIONS.definition("sarathi_msgs/action/GotoPosition_Whatever")


def test_unwritable_places_and_misuse_are_refused_clearly(tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    with pytest.raises(RecordingError, match="a_file.* not a directory") as refused:
        Recording(blocker / "bags" / "run", "mcap")
    assert refused.value.code == ErrorCode.INVALID_PARAMETER and "bag_dir" in refused.value.hint
    with pytest.raises(RecordingError, match="not a directory"):
        check_writable(blocker / "deeper", create=False)
    assert check_writable(tmp_path / "new" / "dir", create=False) == tmp_path / "new" / "dir"
    assert not (tmp_path / "new").exists()
    with pytest.raises(RecordingError, match="unknown bag format 'rosbag1'"):
        Recording(tmp_path / "x", "rosbag1")
    (tmp_path / "taken").mkdir()
    with pytest.raises(RecordingError, match="exists already"):
        Recording(tmp_path / "taken")

    recording = Recording(tmp_path / "run")
    recording.add_topic("/a", "std_msgs/msg/String")
    recording.add_topic("/a", "std_msgs/msg/String")  # again: nothing changes
    with pytest.raises(RecordingError, match="recorded as std_msgs/msg/String"):
        recording.add_topic("/a", "sensor_msgs/msg/JointState")
    with pytest.raises(RecordingError, match="not a topic of this recording"):
        recording.write("/b", b"\x00\x01\x00\x00", T0_NS)
    recording.write("/a", exact_cdr(String(data="hi"), "std_msgs/msg/String"), T0_NS)
    summary = recording.close()
    assert recording.close() is summary and summary.message_counts == {"/a": 1}
    with pytest.raises(RecordingError, match="is closed"):
        recording.write("/a", b"", T0_NS)
    with pytest.raises(RecordingError, match="not a rosbag2 bag"):
        Bag(tmp_path / "taken")


def test_a_damaged_bag_is_refused_with_a_hint_not_a_traceback(tmp_path):
    write_bag(tmp_path / "mcap", "mcap")
    data = tmp_path / "mcap" / "mcap.mcap"
    size = data.stat().st_size
    with open(data, "r+b") as stream:  # a chunk's records overwritten, the summary intact: it opens
        stream.seek(size // 4)
        stream.write(b"\xff" * (size // 5))
    with Bag(tmp_path / "mcap") as bag, pytest.raises(RecordingError, match="is damaged: reading failed") as caught:
        list(bag.messages())
    assert caught.value.code == ErrorCode.INVALID_REQUEST and "mcap recover" in caught.value.hint
    write_bag(tmp_path / "db", "sqlite3")
    data = tmp_path / "db" / "db.db3"
    data.write_bytes(data.read_bytes()[:4096])  # cut short
    with pytest.raises(RecordingError, match="cannot read the bag") as caught:
        Bag(tmp_path / "db")
    assert "damaged or cut short" in caught.value.hint


def test_bags_are_named_by_time_and_never_reused(tmp_path):
    import datetime

    when = datetime.datetime(2025, 6, 1, 14, 3, 27)
    first = new_bag_path(tmp_path, when)
    assert first == tmp_path / "2025-06-01_14-03-27"
    first.mkdir()
    assert new_bag_path(tmp_path, when) == tmp_path / "2025-06-01_14-03-27_2"
    assert new_bag_path(tmp_path, when, prefix="demo-") == tmp_path / "demo-2025-06-01_14-03-27"


@pytest.mark.parametrize("bag_format", ["mcap", "sqlite3"])
def test_threads_may_write_at_once(tmp_path, bag_format):
    import threading

    data = exact_cdr(String(data="x" * 100), "std_msgs/msg/String")
    recording = Recording(tmp_path / "run", bag_format)
    recording.add_topic("/a", "std_msgs/msg/String")
    recording.add_topic("/b", "std_msgs/msg/String")

    def write(topic: str, offset: int) -> None:
        for i in range(500):
            recording.write(topic, data, T0_NS + 2 * i + offset)

    threads = [threading.Thread(target=write, args=(t, k)) for k, t in enumerate(("/a", "/b"))]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert recording.close().message_counts == {"/a": 500, "/b": 500}
    with Bag(tmp_path / "run") as bag:
        stamps = [s for _t, s, _d in bag.messages()]
    assert stamps == [T0_NS + i for i in range(1000)]
