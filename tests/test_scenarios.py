import contextlib
import textwrap
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dcte_sb3.world import ScenarioError, bundled_scenarios, distance_map, load_scenario, make_scenario
from dcte_sb3.world.grid import UNREACHABLE

SHARED_MOVINGAI = Path(__file__).resolve().parents[1] / "dcte_sb3" / "world" / "scenarios" / "movingai"


def write(tmp_path, text, name="case.yaml"):
    path = tmp_path / name
    path.write_text(textwrap.dedent(text))
    return path


def test_paper3_matches_its_description(paper3):
    assert paper3.name == "paper3"
    assert paper3.grid.shape == (10, 10)
    assert paper3.starts == [(0, 4), (7, 0), (4, 0)]
    assert paper3.goals == [(9, 4), (7, 9), (4, 9)]
    assert paper3.cell_size_m == 2.0
    assert paper3.grid[1, 1] and not paper3.grid[0, 0]
    assert not paper3.grid.flags.writeable


def test_bundled_scenarios_load_by_name():
    names = bundled_scenarios()
    assert {"paper3", "corridor", "warehouse", "room"} <= set(names)
    warehouse = load_scenario("warehouse")
    assert warehouse.grid.shape == (16, 16) and warehouse.n_robots == 8
    room = load_scenario("room")
    assert room.grid.shape == (32, 32) and room.n_robots == 6
    # first agent of room-32-32-4-even-1.scen: x=9, y=1 -> goal x=29, y=21
    assert room.robots[0].start == (1, 9) and room.robots[0].goal == (21, 29)


def test_corridor_needs_the_siding():
    corridor = load_scenario("corridor")
    free_cells = int((~corridor.grid).sum())
    assert free_cells == corridor.grid.shape[1] + 1
    siding = [tuple(c) for c in np.argwhere(~corridor.grid) if c[0] == 0]
    assert siding == [(0, 5)]


def test_yaml_round_trip_through_to_dict(tmp_path, paper3):
    import yaml

    data = paper3.to_dict()
    data["map"] = "\n".join(data["map"])
    path = tmp_path / "copy.yaml"
    path.write_text(yaml.safe_dump(data))
    again = load_scenario(path)
    np.testing.assert_array_equal(again.grid, paper3.grid)
    assert again.robots == paper3.robots


def test_events_are_parsed_and_sorted(tmp_path):
    path = write(
        tmp_path,
        """
        name: ev
        map: |
          ....
          ....
        robots:
          - {start: [0, 0], goal: [1, 3]}
        events:
          - {t: 7, block: [[0, 2]]}
          - {t: 3, block: [[1, 1], [0, 1]]}
        """,
    )
    scenario = load_scenario(path)
    assert [e.t for e in scenario.events] == [3, 7]
    assert scenario.events[0].cells == ((1, 1), (0, 1))


def test_hash_is_an_obstacle_too(tmp_path):
    path = write(tmp_path, "map: |\n  .#.\n  ...\nrobots:\n  - {start: [0, 0], goal: [0, 2]}\n")
    assert load_scenario(path).grid[0, 1]


def test_map_file_and_scen_file_in_yaml(tmp_path):
    path = tmp_path / "room.yaml"
    path.write_text(
        f"map_file: {SHARED_MOVINGAI / 'room-32-32-4.map'}\n"
        f"scen_file: {SHARED_MOVINGAI / 'room-32-32-4-even-1.scen'}\nnum_robots: 3\n"
    )
    assert load_scenario(path).n_robots == 3
    assert load_scenario(path, num_robots=5).n_robots == 5


def test_scen_file_directly():
    scenario = load_scenario(SHARED_MOVINGAI / "room-32-32-4-even-1.scen", num_robots=4)
    assert scenario.n_robots == 4 and scenario.grid.shape == (32, 32)


BASE_MAP = "map: |\n  ....\n  .@..\n  ....\n"


@pytest.mark.parametrize(
    ("body", "fragments"),
    [
        ("map: |\n  ....\n  ...\nrobots:\n  - {start: [0, 0], goal: [0, 2]}\n", ["row 1 has 3 cells", "row 0 has 4"]),
        ("map: |\n  ..x.\nrobots:\n  - {start: [0, 0], goal: [0, 2]}\n", ["unknown map character 'x'", "[0, 2]"]),
        (
            BASE_MAP + "robots:\n  - {start: [0, 0], goal: [0, 3]}\n  - {start: [3, 0], goal: [2, 3]}\n",
            ["robot 2 start [3, 0]", "out of bounds"],
        ),
        (BASE_MAP + "robots:\n  - {start: [0, 0], goal: [1, 1]}\n", ["robot 1 goal [1, 1]", "on an obstacle"]),
        (BASE_MAP + "robots:\n  - {start: [1, 1], goal: [0, 0]}\n", ["robot 1 start [1, 1]", "on an obstacle"]),
        (
            BASE_MAP + "robots:\n  - {start: [0, 0], goal: [2, 3]}\n  - {start: [0, 0], goal: [2, 2]}\n",
            ["robots 1 and 2 share the start cell [0, 0]"],
        ),
        (
            BASE_MAP + "robots:\n  - {start: [0, 0], goal: [2, 3]}\n  - {start: [0, 1], goal: [2, 3]}\n",
            ["robots 1 and 2 share the goal cell [2, 3]"],
        ),
        (
            "map: |\n  .@.\n  .@.\nrobots:\n  - {start: [0, 0], goal: [1, 2]}\n",
            ["robot 1 goal [1, 2] is unreachable from its start [0, 0]"],
        ),
        (BASE_MAP + "robots: []\n", ["no robots"]),
        (BASE_MAP + "robots:\n  - {start: [0, a], goal: [0, 1]}\n", ["robot 1 start must be [row, col]"]),
        (BASE_MAP + "robots:\n  - {start: [0, 0]}\n", ["robot 1 must be a mapping with exactly"]),
        (BASE_MAP + "robot: []\n", ["unknown key(s) robot"]),
        ("robots:\n  - {start: [0, 0], goal: [0, 1]}\n", ["exactly one of 'map' and 'map_file'"]),
        (
            BASE_MAP + "robots:\n  - {start: [0, 0], goal: [0, 3]}\nevents:\n  - {t: 2, block: [[5, 5]]}\n",
            ["event at t=2 blocks [5, 5], out of bounds"],
        ),
        (
            BASE_MAP + "robots:\n  - {start: [0, 0], goal: [0, 3]}\nevents:\n  - {t: 2, block: [[0, 3]]}\n",
            ["blocks robot 1 goal [0, 3]"],
        ),
        (BASE_MAP + "robots:\n  - {start: [0, 0], goal: [0, 3]}\ncell_size_m: -1\n", ["cell_size_m must be positive"]),
        ("map: [unclosed\n", ["malformed YAML", "line"]),
        ("- just\n- a list\n", ["must be a YAML mapping"]),
    ],
)
def test_bad_yaml_is_refused_with_a_clear_message(tmp_path, body, fragments):
    path = write(tmp_path, body)
    with pytest.raises(ScenarioError) as caught:
        load_scenario(path)
    message = str(caught.value)
    assert message.startswith(str(path))
    assert "\n" not in message
    for fragment in fragments:
        assert fragment in message


def test_missing_file_and_unknown_name(tmp_path):
    with pytest.raises(ScenarioError, match="no such file"):
        load_scenario(tmp_path / "absent.yaml")
    with pytest.raises(ScenarioError, match="not a bundled scenario .*paper3"):
        load_scenario("paper4")
    with pytest.raises(ScenarioError, match="unknown scenario file type"):
        load_scenario(write(tmp_path, "x", name="case.txt"))
    with pytest.raises(ScenarioError, match="has no robots"):
        load_scenario(SHARED_MOVINGAI / "room-32-32-4.map")
    with pytest.raises(ScenarioError, match="needs num_robots"):
        load_scenario(SHARED_MOVINGAI / "room-32-32-4-even-1.scen")


def test_unreadable_file(tmp_path):
    path = tmp_path / "binary.yaml"
    path.write_bytes(b"\xff\xfe\x00bad")
    with pytest.raises(ScenarioError, match="cannot be read"):
        load_scenario(path)


@pytest.mark.parametrize(
    ("map_text", "fragment"),
    [
        ("type octile\nheight 2\nwidth 3\nmap\n...\n...\n", None),
        ("type octile\nwidth 3\nheight 2\nmap\n...\n...\n", "in that order"),
        ("tipe octile\nheight 2\nwidth 3\nmap\n...\n...\n", "line 1: expected the MovingAI header"),
        ("type octile\nheight 3\nwidth 3\nmap\n...\n...\n", "header says height 3 but the map has 2 rows"),
        ("type octile\nheight 2\nwidth 3\nmap\n...\n....\n", "map row 1 has 4 characters"),
        ("type octile\nheight 2\nwidth 3\nmap\n...\n.?.\n", "unknown map character '?' at cell [1, 1]"),
        ("type octile\nheight two\nwidth 3\nmap\n...\n...\n", "must be integers"),
    ],
)
def test_movingai_map_errors(tmp_path, map_text, fragment):
    (tmp_path / "m.map").write_text(map_text)
    (tmp_path / "m.scen").write_text("version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t3.0\n")
    if fragment is None:
        scenario = load_scenario(tmp_path / "m.scen", num_robots=1)
        assert scenario.robots[0].start == (0, 0) and scenario.robots[0].goal == (1, 2)
        return
    with pytest.raises(ScenarioError, match="m.map") as caught:
        load_scenario(tmp_path / "m.scen", num_robots=1)
    assert fragment in str(caught.value)


@pytest.mark.parametrize(
    ("scen_text", "fragment"),
    [
        ("0\tm.map\t3\t2\t0\t0\t2\t1\t3.0\n", "line 1: a MovingAI scenario starts with 'version 1'"),
        ("version 1\n0\tm.map\t3\t2\t0\t0\t2\n", "line 2: expected 9 fields, got 7"),
        ("version 1\n0\tm.map\t4\t2\t0\t0\t2\t1\t3.0\n", "line 2: agent map size 2x4 does not fit the 2x3 map"),
        ("version 1\n0\tm.map\t3\t2\tx\t0\t2\t1\t3.0\n", "line 2: map size and coordinates must be integers"),
        ("version 1\n0\tm.map\t3\t2\t0\t0\t2\t1\t3.0\n", "num_robots is 2 but the file has only 1 agents"),
    ],
)
def test_movingai_scen_errors(tmp_path, scen_text, fragment):
    (tmp_path / "m.map").write_text("type octile\nheight 2\nwidth 3\nmap\n...\n...\n")
    (tmp_path / "m.scen").write_text(scen_text)
    with pytest.raises(ScenarioError, match="m.scen") as caught:
        load_scenario(tmp_path / "m.scen", num_robots=2 if "num_robots is 2" in fragment else 1)
    assert fragment in str(caught.value)


def test_make_scenario_validates_in_memory():
    grid = np.zeros((3, 3), dtype=bool)
    scenario = make_scenario(grid, [((0, 0), (2, 2))], name="tiny")
    assert scenario.n_robots == 1
    with pytest.raises(ScenarioError, match="robot 1: a cell is"):
        make_scenario(grid, [((0, 0, 0), (2, 2))])
    with pytest.raises(ScenarioError, match="non-empty 2-D"):
        make_scenario(np.zeros(3, dtype=bool), [((0, 0), (2, 2))])


def test_distance_map_is_bfs(paper3):
    dist = distance_map(paper3.grid, (0, 4))
    assert dist[0, 4] == 0 and dist[9, 4] == 9
    assert dist[1, 1] == UNREACHABLE
    free = ~paper3.grid
    assert (dist[free] >= 0).all()  # paper3's free cells are all connected
    rows, cols = paper3.grid.shape
    for row, col in np.argwhere(free):
        neighbours = [
            dist[r, c]
            for r, c in ((row - 1, col), (row + 1, col), (row, col - 1), (row, col + 1))
            if 0 <= r < rows and 0 <= c < cols and free[r, c]
        ]
        # free neighbours differ by at most one, and every cell but the source has one step closer
        assert all(abs(d - dist[row, col]) <= 1 for d in neighbours)
        assert dist[row, col] == 0 or min(neighbours) == dist[row, col] - 1


@settings(max_examples=60, deadline=None)
@given(st.text(max_size=200))
def test_loader_fed_arbitrary_text_raises_only_scenario_error(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("fuzz") / "case.yaml"
    path.write_text(text)
    with contextlib.suppress(ScenarioError):
        load_scenario(path)
