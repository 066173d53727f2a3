"""mppi_client: a small typed Python client for mppi-server (mppi.v1.ControlService and
PrimitiveService), over the stubs the build generates (PYTHONPATH=build/client/python).

    import mppi_client
    with mppi_client.Client("127.0.0.1:50051") as client:
        session = client.open_session([(4, 0, 5), (7, 3, 5)], settings={"rollouts": 256})
        command = session.step(mppi_client.State(position=(0, 0, 5)), stamp_s=0.0)
        session.close()

Errors from the server arrive as grpc.RpcError with its status code (INVALID_ARGUMENT naming
the field of a bad config or state).
"""
import dataclasses
import queue
import threading
from typing import Dict, Iterable, Optional, Sequence, Tuple

import grpc

from mppi.v1 import control_pb2, control_pb2_grpc, primitives_pb2, primitives_pb2_grpc

Vec3 = Tuple[float, float, float]

__all__ = ["Client", "Session", "State", "Command", "Vec3", "control_pb2", "primitives_pb2"]


@dataclasses.dataclass
class State:
    """A drone state in the server's frame: world position [m], unit quaternion (w, x, y, z),
    world velocity [m/s], body rates [rad/s]."""
    position: Vec3 = (0.0, 0.0, 0.0)
    orientation: Tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    velocity: Vec3 = (0.0, 0.0, 0.0)
    body_rate: Vec3 = (0.0, 0.0, 0.0)


@dataclasses.dataclass
class Command:
    """The answer to one state: collective thrust [N] and body rates [rad/s] to fly until
    valid_for_s after the state's stamp, and where the track stands."""
    sequence: int
    thrust: float
    body_rate: Vec3
    valid_for_s: float
    track_complete: bool
    waypoints_passed: int
    next_waypoint: int
    solve_s: float
    message: control_pb2.Command  # everything else (tracking, primitive id, diagnostics)


def _vec(v: Sequence[float], out) -> None:
    out.x, out.y, out.z = (float(c) for c in v)


class Session:
    """One control session: a bidirectional stream whose first message was the config."""

    def __init__(self, stub: control_pb2_grpc.ControlServiceStub, config: control_pb2.SessionConfig,
                 timeout_s: float):
        self._requests: "queue.Queue[Optional[control_pb2.ControlRequest]]" = queue.Queue()
        self._requests.put(control_pb2.ControlRequest(config=config))
        self._responses = stub.Control(iter(self._requests.get, None))
        self._lock = threading.Lock()
        self._sequence = 0
        first = next(self._responses)  # raises grpc.RpcError when the config is refused
        if not first.HasField("accepted"):
            raise RuntimeError("the server answered the config without SessionAccepted")
        self.accepted: control_pb2.SessionAccepted = first.accepted
        self._timeout_s = timeout_s

    @property
    def control_period_s(self) -> float:
        return self.accepted.settings.control_period_s

    def step(self, state: State, stamp_s: float) -> Command:
        """Sends one state (stamped at stamp_s of the drone's clock) and returns its command."""
        with self._lock:
            self._sequence += 1
            msg = control_pb2.DroneState(sequence=self._sequence, stamp_ns=int(round(stamp_s * 1e9)))
            _vec(state.position, msg.position_m)
            msg.orientation.w, msg.orientation.x, msg.orientation.y, msg.orientation.z = (
                float(c) for c in state.orientation)
            _vec(state.velocity, msg.velocity_m_s)
            _vec(state.body_rate, msg.body_rate_rad_s)
            self._requests.put(control_pb2.ControlRequest(state=msg))
            for response in self._responses:
                if response.HasField("command") and response.command.sequence == self._sequence:
                    c = response.command
                    return Command(c.sequence, c.collective_thrust_n,
                                   (c.body_rate_rad_s.x, c.body_rate_rad_s.y, c.body_rate_rad_s.z), c.valid_for_s,
                                   c.status == control_pb2.COMMAND_STATUS_TRACK_COMPLETE, c.waypoints_passed,
                                   c.next_waypoint, c.solve_duration_s, c)
            raise RuntimeError("the session ended without answering the state")

    def update(self, waypoints: Optional[Iterable[Vec3]] = None, append: bool = False,
               cylinders: Optional[Iterable[Tuple[float, float, float, float, float]]] = None,
               reference_speed_m_s: Optional[float] = None) -> control_pb2.SessionUpdated:
        """A mission planner's change between two steps: `waypoints` replace the ones not yet
        passed (or, with append=True, follow the last); `cylinders` replace every obstacle (an
        empty list clears them); a new pace. The plan stays warm. Returns the task as flown."""
        u = control_pb2.SessionUpdate()
        if waypoints is not None:
            u.waypoint_change = (control_pb2.SessionUpdate.WAYPOINT_CHANGE_APPEND if append
                                 else control_pb2.SessionUpdate.WAYPOINT_CHANGE_REPLACE)
            for w in waypoints:
                _vec(w, u.waypoints_m.add())
        if cylinders is not None:
            u.replace_obstacles = True
            for x, y, radius, z_min, z_max in cylinders:
                o = u.obstacles.add()
                o.center_x_m, o.center_y_m, o.radius_m, o.z_min_m, o.z_max_m = x, y, radius, z_min, z_max
        if reference_speed_m_s is not None:
            u.reference_speed_m_s = reference_speed_m_s
        with self._lock:
            self._requests.put(control_pb2.ControlRequest(update=u))
            for response in self._responses:  # raises grpc.RpcError for a refused update
                if response.HasField("updated"):
                    return response.updated
            raise RuntimeError("the session ended without acknowledging the update")

    def close(self) -> None:
        """Half-closes the stream and waits for the server to end it."""
        self._requests.put(None)
        for _ in self._responses:
            pass


class Client:
    """A connection to mppi-server. `address`: host:port, or a name resolving to several
    servers (dns:///..., ipv4:a:p,b:p)."""

    def __init__(self, address: str = "127.0.0.1:50051", timeout_s: float = 10.0):
        self.channel = grpc.insecure_channel(address)
        self.control = control_pb2_grpc.ControlServiceStub(self.channel)
        self.primitives = primitives_pb2_grpc.PrimitiveServiceStub(self.channel)
        self.timeout_s = timeout_s

    def __enter__(self) -> "Client":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.channel.close()

    def capabilities(self) -> control_pb2.GetCapabilitiesResponse:
        """Presets, backends, default settings (and per preset), limits, devices."""
        return self.control.GetCapabilities(control_pb2.GetCapabilitiesRequest(), timeout=self.timeout_s)

    def open_session(self, waypoints: Iterable[Vec3], preset: str = "thesis-sim",
                     settings: Optional[Dict[str, object]] = None, backend: str = "",
                     client_name: str = "mppi_client.py",
                     cylinders: Iterable[Tuple[float, float, float, float, float]] = ()) -> Session:
        """Opens a session through `waypoints`. `settings` names ControllerSettings fields (their
        proto names, e.g. {"rollouts": 256, "reference": "REFERENCE_LINEAR"}); the rest keep the
        server's defaults. `cylinders`: (x, y, radius, z_min, z_max) obstacles."""
        config = control_pb2.SessionConfig(preset=preset, backend=backend, client_name=client_name)
        for w in waypoints:
            _vec(w, config.waypoints_m.add())
        for name, value in (settings or {}).items():
            field = config.settings.DESCRIPTOR.fields_by_name.get(name)
            if field is None:
                raise ValueError(f"no setting {name!r} (ControllerSettings fields: "
                                 f"{', '.join(sorted(config.settings.DESCRIPTOR.fields_by_name))})")
            if field.enum_type is not None and isinstance(value, str):
                value = field.enum_type.values_by_name[value].number
            if field.label == field.LABEL_REPEATED:
                getattr(config.settings, name).extend(value)
            elif field.message_type is not None:
                getattr(config.settings, name).CopyFrom(value)
            else:
                setattr(config.settings, name, value)
        for x, y, radius, z_min, z_max in cylinders:
            o = config.obstacles.add()
            o.center_x_m, o.center_y_m, o.radius_m, o.z_min_m, o.z_max_m = x, y, radius, z_min, z_max
        return Session(self.control, config, self.timeout_s)

    def query_primitive(self, model: str, w1: Vec3, w2: Vec3, w3: Vec3) -> primitives_pb2.QueryPrimitiveResponse:
        """Alg. 6: the stored primitive for a waypoint triplet, moved onto it."""
        request = primitives_pb2.QueryPrimitiveRequest(model=model)
        _vec(w1, request.w1_m)
        _vec(w2, request.w2_m)
        _vec(w3, request.w3_m)
        return self.primitives.QueryPrimitive(request, timeout=self.timeout_s)

    def prepare_mission(self, model: str, start: Vec3, waypoints: Iterable[Vec3], name: str = "",
                        timeout_s: float = 600.0,
                        cylinders: Iterable[Tuple[float, float, float, float, float]] = ()
                        ) -> primitives_pb2.PrepareMissionResponse:
        """Has the server solve and store the course's own primitives before take-off (one per
        waypoint triplet; about half a second each on one core); a rerun of the same course is
        answered from the database. Blocks until the server's index holds them. `cylinders`:
        (x, y, radius, z_min, z_max) obstacles the solver keeps out of, as in open_session."""
        request = primitives_pb2.PrepareMissionRequest(model=model, name=name)
        _vec(start, request.start_m)
        for w in waypoints:
            _vec(w, request.waypoints_m.add())
        for x, y, radius, z_min, z_max in cylinders:
            o = request.obstacles.add()
            o.center_x_m, o.center_y_m, o.radius_m, o.z_min_m, o.z_max_m = x, y, radius, z_min, z_max
        return self.primitives.PrepareMission(request, timeout=timeout_s)
