"""One robot's whole decision loop, pure: an Observation and an inbox in, a StepReply out.

Stage 2 keeps the team on one grid even when the radio graph split during stage 1 and two
parts froze different grids: a robot that freezes its grid stamps it with its own id and the
step it froze it (the grid's origin, `origin_of`); whenever a robot hears a stage-2 neighbour
whose grid has a lower origin, it adopts that grid exactly (a stage-1 robot adopts any
stage-2 neighbour's grid). The lowest id's grid thus spreads through the team as robots meet,
and merging maps is only done between robots with the same origin. The step makes an origin
name one grid even when a robot restarted with its id freezes another (a ROS robot process
restarted with no state, alone at first): that later grid loses to the team's. Adopting a
different lattice drops the map, whose labels no longer mean anything; adopting the same
lattice only relabels it.

Step 0 is the hand-shake: the robot draws its initial heading theta(0) in [0, pi)
(Assumption 3.1), takes q(0) = its own position, and tells the world which grid to sense.
Each later step k applies eq. (1)-(2) in stage 1 or eq. (4)-(5) in stage 2, using only its own
odometry, the ranges and bearings to its neighbours, what it senses, and what its neighbours
sent one step earlier (decoded with the link geometry of the step they were sent in).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from operator import attrgetter

import numpy as np

from . import consensus, policy
from .frames import Link
from .grid import NEIGHBOUR_OFFSETS, Grid, Label, LabelMap, Point, is_neighbour, label_map
from .messages import (
    BLOCKED,
    CONSENSUS,
    OPEN,
    SEARCH,
    VISITED,
    MapFragment,
    Observation,
    RadioMessage,
    RobotStatus,
    SensedVertex,
    StepReply,
    ValueFragment,
)
from .parameters import param
from .robot_map import PeerLedger, Raises, RobotMap

ON_VERTEX = 1e-3  # a robot within this many sides of a vertex stands on it
SENSED_MEMO = 4096  # vertices whose sensing a robot remembers (as the world, SENSE_CACHE)
SNAP = 0.25       # a sensed point within this many sides of one of our vertices is that vertex
MODES = ("search", "patrol")
ORIGIN_STEP_BITS = 20  # an origin is (robot id << 20) | the step its grid froze


def origin_of(robot_id: int, step: int) -> int:
    """The origin of a grid robot `robot_id` froze at `step`: ordered by id first (the lowest
    id's grid wins, as when origins were ids), then by step (of two grids one robot froze, the
    earlier: the one its team took). Fits the messages' uint32 for ids below 4,096; steps
    from 2**20 on share one origin."""
    return robot_id << ORIGIN_STEP_BITS | min(step, (1 << ORIGIN_STEP_BITS) - 1)


@dataclass(frozen=True)
class RobotParams:
    """What a robot is told before the run: the one definition behind the agent node's ROS
    parameters (read-only, with these descriptions and ranges), the launcher's parameter file
    and the direct engine's robots."""

    side: float = param(1.0, "grid side r, metres (the map's)", 1e-6, 1e6)
    consensus_tolerance: float = param(
        1e-6, "stage 1 ends when theta and q moved less than this (radians, sides)", 1e-12, 0.1)
    agree_steps: int = param(3, "steps within the tolerance before stage 2", 1, 1000)
    isolation_steps: int = param(
        10, "stage-1 steps hearing nobody before a robot freezes its own grid", 1, 100000)
    team_size: int = param(3, "robots in the team (one robot needs no neighbours)", 1, 200)
    policy: str = param("paper", "stage-2 policy: " + ", ".join(policy.POLICIES))
    max_delay: int = param(0, "radio delay in steps the robot must be ready to decode", 0, 1000)
    mode: str = param("search", "search: stop when nothing unvisited is known (eq. 5); "
                      "patrol: never stop (eq. 4 alone)")
    targets: int = param(0, "target search: hidden targets the team looks for; a robot stops "
                         "once it knows all are found (0: a plain search)", 0, 1_000_000)

    def __post_init__(self) -> None:
        if not self.side > 0:  # "not >" also refuses NaN
            raise ValueError("side must be positive")
        if not 0 < self.consensus_tolerance < 0.1:
            raise ValueError(f"consensus_tolerance must be in (0, 0.1), got "
                             f"{self.consensus_tolerance}")
        if self.agree_steps < 1:
            raise ValueError("agree_steps must be at least 1")
        if self.isolation_steps < 1:
            raise ValueError("isolation_steps must be at least 1")
        if self.mode not in MODES:
            raise ValueError(f"unknown mode {self.mode!r}: choose one of {', '.join(MODES)}")
        policy.check(self.policy, self.mode)
        if self.targets < 0:
            raise ValueError(f"targets must be 0 or more, got {self.targets}")
        if self.targets and self.mode == "patrol":
            raise ValueError("targets are for a search: a patrol never stops")


NO_MAP, NO_VALUES = MapFragment(), ValueFragment()  # immutable: one of each for every message


_SENDER = attrgetter("sender")


def _fragment(values: dict[Label, int]) -> ValueFragment:
    return ValueFragment(tuple(values), tuple(values.values())) if values else NO_VALUES


@dataclass
class Decoded:
    sender: int
    stage: int
    origin: int
    grid: Grid | None  # None for a peer of our origin whose labels we already map
    entries: list[tuple[Label, int]]
    target: Label | None = None
    visits: list[tuple[Label, int]] = field(default_factory=list)
    edges: list[tuple[Label, int]] = field(default_factory=list)
    finds: list[tuple[Label, int]] = field(default_factory=list)  # (vertex, 1) per find


@dataclass
class Robot:
    robot_id: int
    params: RobotParams
    seed: int
    stage: int = CONSENSUS
    origin: int = 0  # stage 2: origin_of(the robot that froze our grid, the step it did)
    grid: Grid | None = None
    stopped: bool = False
    robot_map: RobotMap = field(default_factory=RobotMap)
    visits: Raises = field(default_factory=Raises)  # patrol: last visit step per vertex
    edges: Raises = field(default_factory=Raises)   # visited vertices: 1 + blocked-edge mask
    finds: Raises = field(default_factory=Raises)   # target search: vertices of found targets
    peers: dict[int, PeerLedger] = field(default_factory=dict)
    rejected_entries: int = 0
    alone: int = 0  # consecutive stage-1 steps without hearing a neighbour

    def __post_init__(self) -> None:
        self.rng = np.random.default_rng([self.seed, self.robot_id])
        self.policy = policy.make(self.params.policy, self.rng, self.robot_id,
                                  self.params.team_size)
        self.agreement = consensus.Agreement(
            self.params.consensus_tolerance,
            self.params.agree_steps,
            need_neighbours=self.params.team_size > 1,
        )
        # step -> (own position, {neighbour id: link}) for decoding delayed messages
        self._geometry: dict[int, tuple[Point, dict[int, Link]]] = {}
        # one tuple per label: the map, the logs and every peer's ledger hold the same
        # object (a label decoded anew costs about 120 bytes, and a ledger holds the map)
        self._labels: dict[Label, Label] = {}
        self._sensed_grid: Grid | None = None  # the grid this step's observation was sensed on
        # vertex -> (sensed_key, candidates, unreachable) of the last sensing there
        self._sensed_memo: dict[Label, tuple[object, tuple[Label, ...], tuple[Label, ...]]] = {}

    # ---------------------------------------------------------------- the step
    def step(self, obs: Observation, inbox: list[RadioMessage]) -> StepReply:
        if obs.robot_id != self.robot_id:
            raise ValueError(f"robot {self.robot_id} got robot {obs.robot_id}'s observation")
        pos = (obs.x, obs.y)
        links = {
            n.id: Link(pos, n.range, n.bearing) for n in obs.neighbours if n.bearing_valid
        }
        geometry = self._geometry
        geometry[obs.step] = (pos, links)
        oldest = obs.step - self.params.max_delay - 2
        # steps are filed in order, oldest first; a stray late one reaches the front, and
        # goes, as soon as the steps filed before it have
        while (first := next(iter(geometry))) < oldest:
            del geometry[first]

        self._sensed_grid = self.grid  # the grid the world sensed: the one we reported last
        if self.grid is None:  # hand-shake
            theta0 = float(self.rng.uniform(0.0, math.pi))
            self.grid = Grid(theta0, pos[0], pos[1], self.params.side)
            return self._reply(obs, pos, self.grid)

        if len(inbox) > 1:
            inbox = sorted(inbox, key=_SENDER)
        decoded = [d for m in inbox if (d := self._decode(m))]
        if self._adopt(decoded):
            # Our sensing this step was for the old grid: stay, sense the new one next step.
            return self._reply(obs, pos, self.grid)
        if self.stage == CONSENSUS:
            target, grid_next = self._consensus_step(obs, pos, decoded)
        else:
            target, grid_next = self._search_step(obs, pos, decoded), self.grid
        self.grid = grid_next
        return self._reply(obs, target, grid_next)

    def _adopt(self, decoded: list[Decoded]) -> bool:
        """Take the grid of the stage-2 neighbour with the lowest origin, if it beats ours."""
        frozen = [d for d in decoded if d.stage == SEARCH and d.origin > 0]
        if not frozen:
            return False
        best = min(frozen, key=lambda d: (d.origin, d.sender))
        if self.stage == SEARCH and best.origin >= self.origin:
            return False
        assert self.grid is not None
        old, new = self.grid, best.grid
        assert new is not None  # decoded from a peer of another origin, or before stage 2
        relabel = label_map(old, new, self._lattice_tolerance) if self.stage == SEARCH else None
        fresh, visits, finds, edges = RobotMap(), Raises(), Raises(), Raises()
        if relabel is not None:
            for mine, theirs in ((self.robot_map, fresh), (self.visits, visits),
                                 (self.finds, finds)):
                for label, value in mine.states.items():
                    theirs.mark(relabel(label), value)
            for label, value in self.edges.states.items():
                edges.mark(relabel(label), 1 + relabel.mask(value - 1))
        self.robot_map, self.visits, self.finds, self.edges = fresh, visits, finds, edges
        self._sensed_memo = {}
        self.peers = {}
        self._labels = {lb: lb for lb in fresh.states}
        self.policy.reset()
        self.grid, self.origin, self.stage = new, best.origin, SEARCH
        return relabel is None

    def _consensus_step(
        self, obs: Observation, pos: Point, decoded: list[Decoded]
    ) -> tuple[Point, Grid]:
        assert self.grid is not None
        target = self._nearest_free_vertex(obs, pos, yield_to_lower=True)
        heard = [d.grid for d in decoded]  # in stage 1 every peer's grid is decoded
        new = consensus.average(self.grid, heard)
        moved = math.hypot(target[0] - pos[0], target[1] - pos[1])
        self.alone = 0 if heard else self.alone + 1
        # A robot cut off from everyone (the radio graph split) would wait forever: after
        # isolation_steps alone it freezes its own grid; meeting others later merges grids.
        if self.agreement.update(self.grid, new, heard, moved) or (
            self.alone >= self.params.isolation_steps
        ):
            self.stage, self.origin = SEARCH, origin_of(self.robot_id, obs.step)
        return target, new

    def _search_step(self, obs: Observation, pos: Point, decoded: list[Decoded]) -> Point:
        grid = self.grid
        assert grid is not None
        for d in decoded:
            if d.stage == SEARCH and d.origin == self.origin:
                self.robot_map.merge(d.entries)
                if d.visits:  # the other records travel in few runs
                    self.visits.merge(d.visits)
                if d.edges:
                    self.edges.merge(d.edges)
                if d.finds:
                    self.finds.merge(d.finds)
        for t in obs.targets:
            self.finds.mark(grid.label(t), 1)
        if self.params.targets and len(self.finds.states) >= self.params.targets:
            self.stopped = True  # the team's "predetermined objects" are all found
            return pos
        lb = grid.snap_point(pos[0], pos[1], ON_VERTEX)  # the vertex the robot stands on
        if lb is None:
            # Not on a vertex (a stage-1 move was refused): get onto the grid first.
            self.stopped = False
            return self._nearest_free_vertex(obs, pos, yield_to_lower=False)
        here = self._labels.setdefault(lb, lb)
        self.robot_map.mark(here, VISITED)
        if self.policy.uses_visits:
            self.visits.mark(here, obs.step)
        candidates, unreachable = self._take_in(obs, here, grid)
        if self.policy.uses_edges and (unreachable or self.policy.edges_everywhere):
            usable = set(candidates)
            mask = sum(1 << i for i, (da, db) in enumerate(NEIGHBOUR_OFFSETS)
                       if (here[0] + da, here[1] + db) not in usable)
            self.edges.mark(here, 1 + mask)
        # where each perceived neighbour stands, as its link worked out (range and bearing)
        others = {peer: link.peer for peer, link in self._geometry[obs.step][1].items()}
        view = policy.View(here, candidates, self.robot_map, grid, unreachable,
                           others, self._claims(decoded), obs.step, self.visits.states,
                           self.edges.states)
        nxt = self.policy.choose(view)
        if nxt is None and self.params.mode == "patrol":
            # patrolling has no stop rule: with nothing unvisited known, a random neighbour
            # (eq. 4 without eq. 5), drawn from the robot's own stream like every choice
            nxt = self.policy.any_neighbour(view)
        self.stopped = nxt is None
        return pos if nxt is None else grid.vertex(nxt)

    def _take_in(self, obs: Observation, here: Label, grid: Grid) -> tuple[tuple[Label, ...],
                                                                         tuple[Label, ...]]:
        """Mark what the robot senses from `here` on its map: its free, reachable neighbours
        (the candidates of eq. 4) and the free ones it cannot reach.

        The world names each sensing (`sensed_key`); when the robot stands where it sensed
        the same before, every mark it would make is already on its map (states only rise,
        and a new map empties the memo), so only the two lists are needed, and kept.
        """
        key = obs.sensed_key
        memo = self._sensed_memo
        if key is not None and self._sensed_grid is grid:
            kept = memo.get(here)
            if kept is not None and kept[0] == key:
                return kept[1], kept[2]
        candidates: list[Label] = []
        unreachable: list[Label] = []
        sensed = obs.sensed
        mark = self.robot_map.mark
        for sv, label in zip(sensed, self._sensed_labels(sensed, grid), strict=True):
            if not sv.free:
                mark(label, BLOCKED)
            elif is_neighbour(here, label):
                if sv.reachable:
                    mark(label, OPEN)
                    candidates.append(label)
                else:
                    unreachable.append(label)
        taken = tuple(candidates), tuple(unreachable)
        if key is not None and self._sensed_grid is grid:
            if len(memo) >= SENSED_MEMO:
                memo.clear()
            memo[here] = (key, *taken)
        return taken

    def _claims(self, decoded: list[Decoded]) -> dict[int, Label]:
        return {d.sender: d.target for d in decoded
                if d.target is not None and d.stage == SEARCH and d.origin == self.origin}

    def _nearest_free_vertex(self, obs: Observation, pos: Point, yield_to_lower: bool) -> Point:
        """C[q, theta](p) over the free, reachable vertices the robot senses (eq. 2).

        Two point robots must not settle on one vertex: co-located robots cannot measure a
        bearing to each other, so they could not exchange anything. A robot therefore skips a
        vertex on which a lower-numbered neighbour stands; ties between robots that move onto
        one vertex together are undone the next step.
        """
        occupied: list[Point] = []
        if yield_to_lower:
            for n in obs.neighbours:
                if n.id < self.robot_id:
                    if not n.bearing_valid:
                        occupied.append(pos)
                    else:
                        occupied.append(
                            (pos[0] + n.range * math.cos(n.bearing),
                             pos[1] + n.range * math.sin(n.bearing))
                        )
        tol = ON_VERTEX * self.params.side
        sensed = self._sensed_grid
        assert sensed is not None
        options = sorted(
            (math.hypot(x - pos[0], y - pos[1]), x, y)
            for sv in obs.sensed if sv.free and sv.reachable
            for x, y in (sensed.vertex(sv.label),)
        )
        for _, x, y in options:
            if not any(math.hypot(x - ox, y - oy) <= tol for ox, oy in occupied):
                return (x, y)
        return pos

    # ------------------------------------------------------------- the radio
    def _ledger(self, peer: int) -> PeerLedger:
        if peer not in self.peers:
            self.peers[peer] = PeerLedger()
        return self.peers[peer]

    def _decode(self, m: RadioMessage) -> Decoded | None:
        geometry = self._geometry.get(m.seq)
        if geometry is None or m.sender not in geometry[1] or m.receiver != self.robot_id:
            return None  # we did not see the sender when it sent: no way to decode
        link = geometry[1][m.sender]
        ledger = self._ledger(m.sender)
        if ledger.origin != m.origin:  # the peer changed grid: what it knew is void
            ledger = self.peers[m.sender] = PeerLedger(origin=m.origin)
        ledger.stage = m.stage
        ledger.last_seq = max(ledger.last_seq, m.seq)
        if m.ack >= 0:
            ledger.acknowledge(m.ack)
        same = self.grid is not None and self.stage == SEARCH and m.origin == self.origin
        grid = None
        if not same or ledger.relabel is None:
            # consensus and adopting read the peer's grid; a peer of our origin has ours up
            # to a basis, and once the labels map is known its grid is never read again
            qx, qy = link.decode_point(m.qx, m.qy)
            grid = Grid(link.decode_angle(m.theta) % (2 * math.pi), qx, qy, self.params.side)
        decoded = Decoded(m.sender, m.stage, m.origin, grid, [])
        if not same:
            return decoded
        # a peer's grid changes only with its origin (a new ledger), ours only with ours
        # (every ledger dropped): one map per ledger
        if ledger.relabel is None:
            assert grid is not None and self.grid is not None
            ledger.relabel = label_map(grid, self.grid, self._lattice_tolerance)
        relabel = ledger.relabel
        if relabel is None:  # one origin is one lattice: this cannot happen but by corruption
            self.rejected_entries += sum(map(len, (m.map, m.visits, m.edges, m.finds)))
            return decoded
        if m.map.state:
            decoded.entries = self._values(relabel, m.map.labels, m.map.state)
            ledger.learn(decoded.entries)
        if m.target is not None:
            decoded.target = self._mapped(relabel, (m.target,))[0]
        if m.visits.value:
            decoded.visits = self._values(relabel, m.visits.labels, m.visits.value)
            ledger.visits.learn(decoded.visits)
        if m.edges.value:
            decoded.edges = self._values(relabel, m.edges.labels, m.edges.value)
            if not relabel.identity:
                decoded.edges = [(lb, 1 + relabel.mask(v - 1)) for lb, v in decoded.edges]
            ledger.edges.learn(decoded.edges)
        if m.finds.value:
            decoded.finds = self._values(relabel, m.finds.labels, m.finds.value)
            ledger.finds.learn(decoded.finds)
        return decoded

    @property
    def _lattice_tolerance(self) -> float:
        """Grids of one origin are one lattice up to rounding; this much is rounding."""
        return self.params.consensus_tolerance * 100

    def _values(self, relabel: LabelMap, labels: tuple[Label, ...],
                values: tuple[int, ...]) -> list[tuple[Label, int]]:
        """A fragment's (label, value) pairs at our labels."""
        return list(zip(self._mapped(relabel, labels), values, strict=True))

    def _mapped(self, relabel: LabelMap, labels: tuple[Label, ...]) -> list[Label]:
        """The sender's labels as ours, as the objects this robot already holds for them."""
        known = self._labels
        ours = labels if relabel.identity else map(relabel, labels)
        return [known.setdefault(lb, lb) for lb in ours]

    def _sensed_labels(self, sensed: tuple[SensedVertex, ...], grid: Grid) -> list[Label]:
        """The sensed vertices as labels of `grid`, as the objects this robot already holds
        for them: the world's labels are those of the grid it sensed, which is `grid` unless
        the robot has just adopted another basis of the same lattice (then they are moved
        across, vertex by vertex)."""
        known = self._labels
        if self._sensed_grid is grid:
            return [known.setdefault(lb := sv.label, lb) for sv in sensed]
        old = self._sensed_grid
        assert old is not None
        points = [old.vertex(sv.label) for sv in sensed]
        labels = grid.snap([p[0] for p in points], [p[1] for p in points], SNAP)
        return [known.setdefault(lb, lb) if lb is not None else grid.label(p)
                for lb, p in zip(labels, points, strict=True)]

    def _shares_with(self, ledger: PeerLedger) -> bool:
        """Fragments go to a peer in stage 2 on our grid (our origin), as far as we know."""
        return self.stage == SEARCH and ledger.stage == SEARCH and ledger.origin == self.origin

    def _reply(self, obs: Observation, target: Point, grid_next: Grid) -> StepReply:
        _, links = self._geometry[obs.step]
        claim = self.policy.target if self.stage == SEARCH and self.grid is not None else None
        outbox = []
        patience = 2 + 2 * self.params.max_delay  # an ack is back this long after its message
        # what the other records send is the same for every link of this step
        uses_visits, uses_edges = self.policy.uses_visits, self.policy.uses_edges
        any_finds = bool(self.finds.log)  # a target search's finds: none in most runs
        for peer in sorted(links):
            link = links[peer]
            ledger = self._ledger(peer)
            fragment, visits, edges, finds = NO_MAP, NO_VALUES, NO_VALUES, NO_VALUES
            if self._shares_with(ledger):
                delta = ledger.outgoing(self.robot_map, obs.step, patience)
                if delta:
                    fragment = MapFragment(tuple(delta), tuple(delta.values()))
                if uses_visits:
                    visits = _fragment(ledger.visits.outgoing(self.visits, obs.step, patience))
                if uses_edges:
                    edges = _fragment(ledger.edges.outgoing(self.edges, obs.step, patience))
                if any_finds:
                    finds = _fragment(ledger.finds.outgoing(self.finds, obs.step, patience))
            qx, qy = link.encode_point(grid_next.qx, grid_next.qy)
            outbox.append(
                RadioMessage(
                    sender=self.robot_id,
                    receiver=peer,
                    seq=obs.step,
                    ack=ledger.last_seq,
                    stage=self.stage,
                    origin=self.origin,
                    theta=link.encode_angle(grid_next.theta),
                    qx=float(qx),
                    qy=float(qy),
                    map=fragment,
                    target=claim,
                    visits=visits,
                    edges=edges,
                    finds=finds,
                )
            )
        status = RobotStatus(
            step=obs.step,
            robot_id=self.robot_id,
            stage=self.stage,
            stopped=self.stopped,
            theta=grid_next.theta,
            qx=grid_next.qx,
            qy=grid_next.qy,
            x=target[0],
            y=target[1],
            known=len(self.robot_map.states),
            visited=self.robot_map.visited_count,
            open=self.robot_map.open_count,
            origin=self.origin,
            policy=self.params.policy,
            targets_known=len(self.finds.states),
        )
        return StepReply(tuple(outbox), status)
