"""Plain mirrors of the trigrid_msgs types that robots and the world exchange.

The core and the direct engine pass these; the ROS nodes convert them to and from
trigrid_msgs (convert.py) without loss, which is what makes both paths give the same run.

The ones made every step (observations, radio messages, states, moves) are plain dataclasses,
not frozen ones: a frozen dataclass sets each field through object.__setattr__, and that was a
sixth of a direct-engine step. Nothing changes them once made. The fragments stay frozen:
every message with no news shares one (robot.NO_MAP).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from .grid import Label

CONSENSUS = 1
SEARCH = 2

BLOCKED = 1
OPEN = 2
VISITED = 3


@dataclass
class Neighbour:
    id: int
    range: float
    bearing: float
    bearing_valid: bool = True


@dataclass
class SensedVertex:
    """Vertex (a, b) of the grid the robot reported last, as the world sensed it: a label
    names the vertex in any frame, so the world need not send (nor the robot snap) a point."""

    a: int
    b: int
    free: bool
    reachable: bool

    @property
    def label(self) -> Label:
        return (self.a, self.b)


@dataclass
class Observation:
    step: int
    robot_id: int
    x: float
    y: float
    moved: bool
    neighbours: tuple[Neighbour, ...] = ()
    sensed: tuple[SensedVertex, ...] = ()
    finished: bool = False
    targets: tuple[tuple[float, float], ...] = ()  # hidden targets within rs, own frame
    # The world's name for this sensing, not on the wire: two observations with one key
    # sensed the same, so a robot may reuse what it made of the first (the direct engine
    # sets it; over ROS it is None).
    sensed_key: object = field(default=None, compare=False)


@dataclass(frozen=True)
class MapFragment:
    """Map states a receiver may lack, at labels of the grid its message carries."""

    labels: tuple[Label, ...] = ()
    state: tuple[int, ...] = ()

    def __len__(self) -> int:
        return len(self.state)


@dataclass(frozen=True)
class ValueFragment:
    """Vertex values a receiver may lack (last visit steps, edge masks, finds), at labels of
    the grid its message carries."""

    labels: tuple[Label, ...] = ()
    value: tuple[int, ...] = ()

    def __len__(self) -> int:
        return len(self.value)


@dataclass
class RadioMessage:
    """One robot-to-robot message. The grid (theta, q) is in the link frame (Remark 3.1);
    every vertex it names is a label of that grid, so nothing in it needs a shared frame."""

    sender: int
    receiver: int
    seq: int
    ack: int
    stage: int
    origin: int
    theta: float
    qx: float
    qy: float
    map: MapFragment = field(default_factory=MapFragment)
    target: Label | None = None  # the sender's declared target
    visits: ValueFragment = field(default_factory=ValueFragment)  # patrol: last visits
    edges: ValueFragment = field(default_factory=ValueFragment)   # blocked-edge masks
    finds: ValueFragment = field(default_factory=ValueFragment)   # targets found (value 1)


@dataclass
class MoveCommand:
    step: int
    robot_id: int
    tx: float
    ty: float
    theta: float
    qx: float
    qy: float


@dataclass
class RobotStatus:
    step: int
    robot_id: int
    stage: int
    stopped: bool
    theta: float
    qx: float
    qy: float
    x: float
    y: float
    known: int = 0
    visited: int = 0
    open: int = 0
    origin: int = 0
    policy: str = ""
    targets_known: int = 0  # target search: the found targets this robot knows of

    @property
    def move(self) -> MoveCommand:
        """The move the status announces: (x, y) is where the robot goes this step, the grid
        the one it senses next. A robot's state is its move command on the wire."""
        return MoveCommand(self.step, self.robot_id, self.x, self.y, self.theta, self.qx,
                           self.qy)


@dataclass
class StepReply:
    # a robot's messages; the world node's are wire_size.Relayed, the bytes as sent: the
    # world reads only their sender, receiver and seq
    outbox: tuple[RadioMessage, ...]
    status: RobotStatus
    wire: tuple[int, int] | None = None  # the outbox's bytes and map bytes, if it came as bytes

    @property
    def move(self) -> MoveCommand:
        """Read from the status, as the world node reads it from a robot's state message:
        one source for both engines."""
        return self.status.move
