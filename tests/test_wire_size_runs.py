"""The radio budget of a whole run: the world counts every serialized outbox byte."""

from __future__ import annotations

from rclpy.serialization import serialize_message

from trigrid_agent import convert
from trigrid_agent.messages import RadioMessage
from trigrid_world import engine
from trigrid_world.params import RunParams


def wire(step: int, robot: int, msgs: list[RadioMessage]) -> bytes:
    return serialize_message(convert.batch_to_msg(step, robot, msgs))


def test_the_world_counts_every_outbox_byte():
    """radio_bytes_per_robot_step is the serialized outboxes over the replies of the run."""
    sizes: list[int] = []

    def on_step(world, ex) -> None:
        for i, r in ex.replies.items():
            sizes.append(len(wire(r.move.step, i, list(r.outbox))))

    world = engine.run(RunParams(map="corridors", robots=4, seed=3), on_step)
    s = world.summary()
    assert s["radio_bytes"] == sum(sizes)
    assert s["radio_bytes_per_robot_step"] == round(sum(sizes) / len(sizes), 3)
    assert 0 < s["radio_map_share"] < 1
