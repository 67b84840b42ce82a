"""The host section of a split system, its Fast DDS profile, and the managers' hello."""

import threading
import time
import xml.etree.ElementTree as ET

import pytest

from sarathi_core.bringup import hosts
from sarathi_core.bringup.config import parse_config
from sarathi_core.framework.errors import ConfigError
from sarathi_sim.ports import free_udp_ports

NS = "{http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles}"
CELL = {"name": "cell", "address": "10.77.0.1", "peers": {"server": "10.77.0.2"}}


def test_a_host_section_is_read_with_its_defaults():
    config = parse_config(
        "host: {name: cell, address: 10.77.0.1, peers: {server: '10.77.0.2:7500'}}\ncomponents:\n  robot:\n",
        ["robot", "event_processor"],
    )
    host = config.host
    assert (host.name, host.address, host.discovery_range) == ("cell", "10.77.0.1", "SYSTEM_DEFAULT")
    assert host.peers == (hosts.Peer("server", "10.77.0.2", 7500),)
    assert host.effective_domain_id({"ROS_DOMAIN_ID": "7"}) == 7
    assert parse_config("components:\n  robot:\n", ["robot", "event_processor"]).host is None


@pytest.mark.parametrize(
    ("change", "says"),
    [
        ({"address": "cell.local"}, "not an IPv4 address"),
        ({"peers": {}}, "host.peers"),
        ({"peers": {"cell": "10.77.0.2"}}, "this host's own name"),
        ({"discovery_range": "EVERYWHERE"}, "discovery_range"),
        ({"domain_id": 300}, "domain_id"),
        ({"peer_lease_s": 0}, "peer_lease_s"),
        ({"colour": "red"}, "unknown key"),
    ],
)
def test_a_bad_host_section_is_refused_with_the_place(change, says):
    with pytest.raises(ConfigError) as refused:
        hosts.parse_host({**CELL, **change}, "cell.yaml")
    assert says in refused.value.message and "cell.yaml" in refused.value.message and refused.value.hint


def test_the_profile_discovers_by_unicast_only_on_loopback_and_the_hosts_address():
    base = '<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"><log><use_default>FALSE</use_default></log></dds>'
    root = ET.fromstring(hosts.fastdds_profile(hosts.parse_host(CELL, "x"), base))
    assert root.find(f"{NS}log") is not None  # the base settings stay
    participant = root.find(f"{NS}profiles/{NS}participant")
    assert participant.get("is_default_profile") == "true"
    builtin = participant.find(f"{NS}rtps/{NS}builtin")
    peers = [a.text for a in builtin.iter(f"{NS}address") if a is not None]
    assert peers == ["127.0.0.1", "10.77.0.2"]
    assert builtin.find(f"{NS}metatrafficMulticastLocatorList") is None
    assert builtin.find(f"{NS}metatrafficUnicastLocatorList/{NS}locator/{NS}udpv4") is not None  # no multicast
    assert participant.find(f"{NS}rtps/{NS}useBuiltinTransports").text == "false"
    udp = [t for t in root.iter(f"{NS}transport_descriptor") if t.find(f"{NS}type").text == "UDPv4"][0]
    assert [a.text for a in udp.iter(f"{NS}address")] == ["127.0.0.1", "10.77.0.1"]


def test_the_environment_of_a_host_does_not_stack_profiles_when_applied_twice(tmp_path):
    base = tmp_path / "fastdds.xml"
    base.write_text('<dds xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"/>')
    host = hosts.parse_host({**CELL, "domain_id": 5}, "x")
    first = hosts.host_environment(host, tmp_path / "p", {"FASTRTPS_DEFAULT_PROFILES_FILE": str(base)})
    again = hosts.host_environment(host, tmp_path / "p", first)
    assert first == again and first["ROS_DOMAIN_ID"] == "5"
    assert first["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SYSTEM_DEFAULT"
    profile = open(first["FASTRTPS_DEFAULT_PROFILES_FILE"]).read()
    assert profile.count("<profiles>") == 1
    static = hosts.host_environment(hosts.parse_host({**CELL, "discovery_range": "localhost"}, "x"), tmp_path, {})
    assert static["ROS_STATIC_PEERS"] == "10.77.0.2" and static["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"


def test_peers_on_another_domain_or_with_the_same_component_are_refused():
    mine = {"domain_id": 0, "config": "cell.yaml", "components": {"robot": "active"}}
    with pytest.raises(hosts.HostError, match="ROS_DOMAIN_ID=3"):
        hosts.check_peers("cell", mine, {"server": {"domain_id": 3, "components": {}}})
    with pytest.raises(hosts.HostError, match="robot is named on two hosts") as refused:
        hosts.check_peers(
            "cell", mine, {"server": {"domain_id": 0, "config": "server.yaml", "components": {"robot": ""}}}
        )
    assert "server.yaml" in refused.value.message and "one host's config" in refused.value.hint
    hosts.check_peers("cell", mine, {"server": {"domain_id": 0, "components": {"path_planner": ""}}})


def _pair(lease_s=0.25, timeout_s=5.0):
    a_port, b_port = free_udp_ports(2)
    common = {"address": "127.0.0.1", "peer_lease_s": lease_s, "peer_timeout_s": timeout_s}
    a = hosts.parse_host({**common, "name": "a", "hello_port": a_port, "peers": {"b": f"127.0.0.1:{b_port}"}}, "a")
    b = hosts.parse_host({**common, "name": "b", "hello_port": b_port, "peers": {"a": f"127.0.0.1:{a_port}"}}, "b")
    return a, b


def test_two_managers_meet_and_one_falling_silent_is_lost_then_back():
    a, b = _pair()
    events = []
    one = hosts.HelloService(
        a,
        lambda: {"domain_id": 0, "components": {"robot": "active"}},
        lambda peer, _: events.append(("lost", peer.name)),
        lambda peer, _: events.append(("back", peer.name)),
    )
    other = hosts.HelloService(b, lambda: {"domain_id": 0, "components": {"path_planner": "active"}})
    for service in (one, other):
        service.start()
    try:
        met = {}
        thread = threading.Thread(target=lambda: met.update(other.meet_peers()))
        thread.start()
        assert one.meet_peers()["b"]["components"] == {"path_planner": "active"}
        thread.join(10.0)
        assert met["a"]["host"] == "a"
        one.watch()
        time.sleep(0.6)
        assert events == [] and one.components() == {"robot": "a", "path_planner": "b"}
        assert hosts.lookup_table(a) == {"robot": "a", "path_planner": "b"}
        other.close()  # b falls silent
        deadline = time.monotonic() + 5.0
        while ("lost", "b") not in events and time.monotonic() < deadline:
            time.sleep(0.05)
        assert events == [("lost", "b")]
        other = hosts.HelloService(b, lambda: {"domain_id": 0, "components": {}})
        other.start()
        deadline = time.monotonic() + 5.0
        while ("back", "b") not in events and time.monotonic() < deadline:
            time.sleep(0.05)
        assert events == [("lost", "b"), ("back", "b")]
    finally:
        one.close()
        other.close()


def test_a_peer_that_does_not_answer_is_named_with_a_hint():
    a, _ = _pair(timeout_s=0.5)
    service = hosts.HelloService(a, lambda: {"domain_id": 0, "components": {}})
    service.start()
    try:
        with pytest.raises(hosts.HostError, match="peer b .* does not answer") as refused:
            service.meet_peers()
        assert "firewall" in refused.value.hint and "./sarathi up" in refused.value.hint
    finally:
        service.close()
