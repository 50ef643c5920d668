from trigrid_agent.grid import NEIGHBOUR_OFFSETS
from trigrid_tools.omniscient import cover_steps, edge_masks
from trigrid_world import engine
from trigrid_world.params import RunParams


def line(a0: int, a1: int, b: int = 0) -> dict:
    """Vertices (a0..a1, b), each joined only to its left and right neighbours."""
    masks = {}
    for a in range(a0, a1 + 1):
        mask = 0
        for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS):
            if db != 0 or not a0 <= a + da <= a1:
                mask |= 1 << i
        masks[(a, b)] = 1 + mask
    return masks


def test_a_line_is_walked_end_to_end_or_split_between_its_ends():
    ten = line(0, 9)
    assert cover_steps(ten, [(0, 0)]) == 9
    assert cover_steps(ten, [(4, 0)]) == 4 + 9       # to the nearer end, then to the other
    assert cover_steps(ten, [(0, 0), (9, 0)]) == 4   # five vertices each
    assert cover_steps(ten, [(0, 0), (0, 0)]) == 9   # someone must reach the far end


def test_each_part_is_planned_with_its_own_robots():
    masks = line(0, 9) | line(0, 4, b=5) | line(0, 30, b=10)   # three parts, no edges between
    assert cover_steps(masks, [(0, 0), (2, 5)]) == 9           # the robotless part is not T^
    assert cover_steps(masks, [(0, 5), (2, 5)]) == 2


def test_on_a_map_the_plan_is_never_below_the_lower_bound():
    for robots, seed in ((1, 0), (4, 1), (12, 2)):
        world, _ = engine.through_stage1(RunParams(map="corridors", robots=robots, seed=seed))
        masks = edge_masks(world.wmap, world.reference, world.vertices)
        for (a, b), m in masks.items():   # an edge is free from both of its ends
            for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS):
                w = (a + da, b + db)
                assert (m - 1 >> i & 1) == (w not in masks or masks[w] - 1 >> (i + 3) % 6 & 1)
        assert len(world.search_starts) == robots
        steps = cover_steps(masks, world.search_starts)
        assert world.lower_bound <= steps < len(masks) + world.farthest
