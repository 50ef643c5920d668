"""The world node: runs the clock, is the radio, simulates sensing and motion, records the run.

Each step it publishes every live robot's observation (with its radio inbox), waits for each
robot's outbox and state (which holds its move; robots that miss `step_timeout` are marked
lost), then advances the pure World. Every message it sends or receives goes to the bag byte
for byte: it subscribes raw, records, then deserializes; it serializes once, records, then
publishes the same bytes.
"""

from __future__ import annotations

import json
import shutil
import sys
import time
from collections.abc import Callable
from dataclasses import fields
from pathlib import Path

import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.context import Context
from rclpy.duration import Duration
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.serialization import serialize_message
from rclpy.signals import SignalHandlerOptions

from trigrid_agent import convert, executors, topics, wire_size
from trigrid_agent.messages import RobotStatus, StepReply
from trigrid_agent.parameters import declare, declare_all
from trigrid_agent.signals import StopSignal
from trigrid_agent.step_clock import follow_step_clock, set_step
from trigrid_msgs import msg as tm

from . import scene
from .mapfile import MapError
from .params import RunParams
from .recorder import BagRecorder
from .run_record import (
    clock_msg,
    live_view,
    opening_messages,
    run_topics,
    serialized,
    step_messages,
    summary_msg,
    type_name,
)
from .world import World

Progress = Callable[[World], None]
REPLIES = 2  # messages a robot sends a step: its outbox and its state (which holds its move)
# How long, at most, the world waits for the live robots to acknowledge that the run is over
# before its participant goes: a robot that missed it would learn the end only once
# discovery drops the world (its lease, 20 s by default), and exit 1 instead of 0.
FINISH_ACK_S = 2.0


def robot_namespaces(robot_ids: list[int], given: list[str] | None) -> dict[int, str]:
    """Each robot's namespace: the given ones in id order, else /robot_<i>; MapError (bad
    input, exit 2) when there are not one per robot, or one is not a namespace or repeats."""
    names = [n for n in (given or []) if n]
    if not names:
        return {i: topics.namespace(i) for i in robot_ids}
    try:
        checked = topics.check_namespaces(tuple(n.rstrip("/") or n for n in names),
                                          len(robot_ids), "robot_namespaces")
    except ValueError as exc:
        raise MapError(str(exc)) from None
    return dict(zip(robot_ids, checked, strict=True))


class WorldNode(Node):
    def __init__(self, params: RunParams | None = None, out_dir: str | Path | None = None, *,
                 context: Context | None = None, progress: Progress | None = None,
                 live_port: int = 0, namespaces: list[str] | None = None) -> None:
        super().__init__("world", context=context)
        # the run's time is the step clock it publishes on /clock (step k = k s): it sets its
        # own clock when it publishes, rather than take back its own message
        follow_step_clock(self)
        base = params or RunParams()
        values = declare_all(self, RunParams, {f.name: getattr(base, f.name)
                                               for f in fields(RunParams)})
        for name, value, text, lo, hi in (
            ("out_dir", str(out_dir) if out_dir else "trigrid_run",
             "directory of the run's bag and summary.json", None, None),
            ("step_timeout", 10.0, "seconds to wait for a robot before marking it lost",
             0.05, 3600.0),
            ("ready_timeout", 120.0, "seconds to wait for every robot to come up", 1.0, 3600.0),
            ("live_port", live_port, "> 0: serve the scene to Foxglove on this port",
             0, 65535),
            ("robot_namespaces", list(namespaces or []) or [""],
             "each robot's namespace in id order, e.g. [/robot_1, /scout_2]; [''] or []: "
             "/robot_<i>", None, None),
        ):
            declare(self, name, value, text, lo, hi)
        self.params = RunParams.from_mapping(values)
        self.out_dir = Path(self.get_parameter("out_dir").value)
        self.step_timeout = float(self.get_parameter("step_timeout").value)
        self.ready_timeout = float(self.get_parameter("ready_timeout").value)
        self.progress = progress

        wmap = self.params.world_map()
        self.params = self.params.resolved(wmap)
        self.world = World(wmap, self.params.world_config())
        self.ns = robot_namespaces(self.world.robot_ids,
                                   self.get_parameter("robot_namespaces").value)
        self.finished = False
        self.error: str | None = None
        self.refused = False  # the run was refused as bad input: nothing of it is kept
        self.summary: dict | None = None

        # what this node may remove again if it refuses the run
        self._made_out_dir = not self.out_dir.exists()
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.bag = BagRecorder(self.out_dir / "bag")
        self._pubs: dict[str, object] = {}
        self._ready: set[int] = set()
        self._replies: dict[int, dict[str, object]] = {}
        self._answered = 0  # robots with all their replies in this step: a count, so that a
        # step's 2n messages cost O(n) to check, not O(n^2)
        self._started = time.monotonic()
        self._step_started = 0.0
        self._running = False
        self._rejoining: set[int] = set()
        self._wrong_policy: set[int] = set()

        incoming = {}
        self._subs: dict[str, object] = {}
        for i, ns in self.ns.items():
            incoming |= {topics.outbox(i, ns): (i, "outbox"), topics.state(i, ns): (i, "state")}
        for name, mtype, qos in run_topics(self.world.robot_ids, self.ns):
            self.bag.add_topic(name, type_name(mtype), qos)
            if name in incoming:
                i, kind = incoming[name]
                self._subs[name] = self.create_subscription(
                    mtype, name, self._receiver(i, kind, name), qos, raw=True)
            else:
                self._pubs[name] = self.create_publisher(mtype, name, qos)
        port = int(self.get_parameter("live_port").value)
        self.live = live_view(port, self.world.robot_ids, self.ns) if port > 0 else None
        for name, msg in opening_messages(self.world, self.params):
            self._send(name, msg)
        self._scene = scene.SceneState()
        # steady, not sim time: the world itself moves the step clock forward
        self._timer = self.create_timer(0.05, self._tick,
                                        clock=Clock(clock_type=ClockType.STEADY_TIME))

    # ----------------------------------------------------------- plumbing
    def _send(self, name: str, msg: object) -> None:
        self._send_bytes(name, serialized(msg))

    def _send_bytes(self, name: str, data: bytes) -> None:
        self.bag.write(name, data)
        self._pubs[name].publish(data)  # type: ignore[attr-defined]
        if self.live is not None:
            self.live.log(name, data, self.world.k)

    def _receiver(self, i: int, kind: str, name: str) -> Callable[[bytes], None]:
        def callback(data: bytes) -> None:
            self.bag.write(name, data)
            # an outbox is relayed as its sender sent it: split into messages, not decoded
            msg = (wire_size.split_batch(data) if kind == "outbox"
                   else wire_size.read_status(data))
            if kind == "state" and msg.stage == tm.RobotState.READY:
                if msg.policy != self.params.policy:
                    self._wrong_policy_ready(i, msg.policy)
                    return
                self._ready.add(i)
                if self._running and i in self.world.lost_at:
                    self._rejoining.add(i)  # restarted with the same id: back next step
                return
            if not self._running or msg.step != self.world.k or i not in self.world.live:
                return
            got = self._replies.setdefault(i, {})
            if kind not in got and len(got) == REPLIES - 1:
                self._answered += 1
            got[kind] = msg
            self._maybe_advance()

        return callback

    def _wrong_policy_ready(self, i: int, got: str) -> None:
        """A robot announced another policy than the run's: a team must run one policy.

        Before the clock starts the whole run is refused as bad input; a robot restarted with
        another policy during the run is kept out (it stays lost) and the run goes on.
        """
        why = (f"robot {i} runs policy {got or '(none)'!r} but the run's policy is "
               f"{self.params.policy!r}: start every robot of a run with the run's policy")
        if not self._running:
            self._refuse(why)
        elif i not in self._wrong_policy:
            self._wrong_policy.add(i)
            self.get_logger().error(why + "; it may not rejoin")
            self.world.events.setdefault(self.world.k + 1, []).append(
                f"robot {i} refused: policy {got!r}, not {self.params.policy!r}")

    # ------------------------------------------------------------ the clock
    def _tick(self) -> None:
        if self.finished:
            return
        now = time.monotonic()
        if not self._running:
            if self._all_connected():
                self.get_logger().info(
                    f"{len(self._ready)} robots ready after {now - self._started:.1f} s; "
                    "starting the clock")
                self._running = True
                self._send_step()
            elif now - self._started > self.ready_timeout:
                missing = sorted(set(self.world.robot_ids) - self._ready)
                # which half of discovery failed: did we ever see the robot's state writer?
                heard = [i for i in missing if self._subs[topics.state(i, self.ns[i])]
                         .get_publisher_count() > 0]  # type: ignore[attr-defined]
                self._fail(f"robots {missing} did not come up within {self.ready_timeout:.0f} s"
                           + (f" (of them, {heard} were discovered but never ready)"
                              if heard else ""))
            return
        if now - self._step_started > self.step_timeout:
            late = sorted(i for i in self.world.live if len(self._replies.get(i, {})) < REPLIES)
            for i in late:
                self.get_logger().warning(
                    f"robot {i} missed the {self.step_timeout:.1f} s deadline at step "
                    f"{self.world.k}: marked lost")
                self.world.mark_lost(i)
            self._maybe_advance()

    def _all_connected(self) -> bool:
        if self._ready != set(self.world.robot_ids):
            return False
        for i in self.world.robot_ids:
            name = topics.observation(i, self.ns[i])
            if self._pubs[name].get_subscription_count() < 1:  # type: ignore[attr-defined]
                return False
        return True

    def _send_step(self) -> None:
        self._replies = {}
        self._answered = 0
        clock = clock_msg(self.world.k)
        set_step(self, clock.clock)
        self._send(topics.CLOCK, clock)
        for i in sorted(self._rejoining):
            obs = self._pubs[topics.observation(i, self.ns[i])]
            if obs.get_subscription_count() >= 1:  # type: ignore[attr-defined]
                self.get_logger().info(f"robot {i} is back: rejoins at step {self.world.k}")
                self.world.rejoin(i)
                self._rejoining.discard(i)
        self._step_started = time.monotonic()
        self.world.sense_ahead(sorted(self.world.live))
        for i in sorted(self.world.live):
            obs = wire_size.encode_observation(self.world.observation(i), topics.odom_frame(i),
                                               self.world.inbox(i))  # type: ignore[arg-type]
            self._send_bytes(topics.observation(i, self.ns[i]), obs)

    def _maybe_advance(self) -> None:
        # robots lost this step may have answered, so a full count is the check itself
        if self._answered < len(self.world.live) or any(
                len(self._replies.get(i, {})) < REPLIES for i in self.world.live):
            return
        replies = {}
        for i, r in self._replies.items():
            if i in self.world.live:
                status: RobotStatus = r["state"]  # type: ignore[assignment]
                batch: wire_size.Batch = r["outbox"]  # type: ignore[assignment]
                replies[i] = StepReply(batch.messages, status,  # type: ignore[arg-type]
                                       wire=(batch.size, batch.map_bytes))
        self.world.advance(replies)
        # This step's ground truth and scene are built now, before the next step starts (it
        # may let a restarted robot rejoin); they are serialised and published after the
        # robots have their next step, so that the robots work while we record.
        recorded = step_messages(self.world, self._scene)
        if not self.world.done:
            self._send_step()
        for name, msg in recorded:
            self._send(name, msg)
        self.bag.flush()  # a world killed now still leaves every finished chunk on disk
        if self.progress is not None:
            self.progress(self.world)
        if self.world.done:
            self._finish()

    # ------------------------------------------------------------- the end
    def _finish(self, interrupted: str = "") -> None:
        """End the run: summary to the bag and summary.json, robots told, bag finalized.

        `interrupted` names the signal when the run was stopped; then nothing is published
        (the ROS context may be going down) but the bag and the summary are still written.
        """
        if self.finished:
            return
        summary = self.world.summary()
        summary.update(policy=self.params.policy, bag=str(self.out_dir / "bag"),
                       wall_time_s=round(time.monotonic() - self._started, 3),
                       engine="ros", params=json.loads(self.params.to_json()),
                       ros_domain_id=self.domain_id(),
                       interrupted=bool(interrupted))
        if interrupted:
            summary["end_reason"] = f"interrupted by {interrupted} at step {self.world.k}"
        self.summary = summary
        text = json.dumps(summary, indent=2, sort_keys=True)
        if interrupted:
            self.bag.write(topics.SUMMARY, serialize_message(summary_msg(summary)))
        else:
            self._send(topics.SUMMARY, summary_msg(summary))
            for i in self.world.robot_ids:
                self._send(topics.observation(i, self.ns[i]), tm.Observation(
                    header=convert.step_header(self.world.k, topics.odom_frame(i)),
                    step=self.world.k, robot_id=i, finished=True))
            self._await_acks(sorted(self.world.live))
        self.bag.close()
        self._close_live()
        (self.out_dir / "summary.json").write_text(text + "\n")
        self.finished = True

    def _await_acks(self, robots: list[int]) -> list[int]:
        """Wait, FINISH_ACK_S at most in all, until these robots' readers acknowledged every
        observation (the last one says the run is over): the robots that did not. Every robot
        is checked, once the time is spent without waiting, so one that died since it last
        answered costs the wait but does not keep the others from being checked."""
        deadline = time.monotonic() + FINISH_ACK_S
        missing = []
        for i in robots:
            left = max(0.0, deadline - time.monotonic())
            pub = self._pubs[topics.observation(i, self.ns[i])]
            if not pub.wait_for_all_acked(Duration(nanoseconds=int(left * 1e9))):
                missing.append(i)
        if missing:
            self.get_logger().warning(f"robots {missing} did not acknowledge the end of the "
                                      f"run within {FINISH_ACK_S:g} s")
        return missing

    def _close_live(self) -> None:
        if getattr(self, "live", None) is not None:
            self.live.close()
            self.live = None

    def domain_id(self) -> int:
        return int(self.context.get_domain_id())

    def interrupt(self, signal_name: str) -> None:
        self._finish(interrupted=signal_name)

    def _fail(self, why: str) -> None:
        self.error = why
        self.get_logger().error(why)
        self.bag.close()
        self._close_live()
        self.finished = True

    def _refuse(self, why: str) -> None:
        """Fail as bad input (exit 2): remove the bag, and the output directory if we made it."""
        if self.finished:
            return
        self._fail(why)
        self.refused = True
        shutil.rmtree(self.out_dir / "bag", ignore_errors=True)
        if self._made_out_dir and not any(self.out_dir.iterdir()):
            self.out_dir.rmdir()

    def close(self) -> None:
        """Finalize the bag if the run ends early (a signal, an error)."""
        if not self.bag.closed:
            self.bag.close()
        self._close_live()


def main(argv: list[str] | None = None) -> int:
    stop = StopSignal()
    rclpy.init(args=argv if argv is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        def progress(world: World) -> None:
            print(json.dumps(world.progress()), flush=True)

        node = WorldNode(progress=progress)
        executor = executors.make()
        executor.add_node(node)
        while rclpy.ok() and not node.finished and not stop:
            executor.spin_once(timeout_sec=0.1)
        if stop:
            node.interrupt(stop.name)
            return stop.exit_code
        if node.error:
            print(f"world: {node.error}", file=sys.stderr)
            return 2 if node.refused else 1
        return 0 if node.summary and node.summary["complete"] else 1
    except (MapError, FileExistsError, ParameterException) as exc:   # bad input: exit 2
        print(f"world: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.close()
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
