#!/usr/bin/python3
"""The Python client (client/python, issue 16) against a real mppi-server: capabilities, the
example flight through every waypoint, primitive queries on (a copy of) the shipped database, a
mission prepared, and errors (an unknown setting, a non-finite waypoint) as the user sees them.
  usage: python_client_test.py MPPI_SERVER PYTHON_PACKAGE_DIR EXAMPLES_DIR PRIMITIVE_DB
"""
import math
import os
import shutil
import socket
import subprocess
import sys
import tempfile
import time
import unittest

SERVER, PACKAGE, EXAMPLES, DB = sys.argv[1:5]
sys.path[:0] = [PACKAGE, EXAMPLES]
try:
    import grpc
except ImportError:
    print("SKIP: python3-grpcio is not installed")
    sys.exit(77)
import fly_track  # noqa: E402  (the example, run as a user would)
import mppi_client  # noqa: E402


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class PythonClientTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        # A copy: PrepareMission writes into the file the server serves.
        cls.workdir = tempfile.mkdtemp(prefix="python-client-")
        cls.db = os.path.join(cls.workdir, "primitives.db")
        shutil.copy(DB, cls.db)
        for _ in range(5):
            cls.address = f"127.0.0.1:{free_port()}"
            cls.log = open(os.path.join(os.environ.get("TMPDIR", "/tmp"), f"python-client-{os.getpid()}.log"), "w+")
            cls.server = subprocess.Popen([SERVER, "--listen", cls.address, "--metrics", "", "--threads", "2",
                                           "--primitive-db", cls.db], stdout=cls.log, stderr=subprocess.STDOUT)
            for _ in range(300):  # a loaded machine starts slowly: wait for its line, not a time
                cls.log.seek(0)
                if "listening" in cls.log.read() or cls.server.poll() is not None:
                    break
                time.sleep(0.1)
            if cls.server.poll() is None:
                return
        raise RuntimeError("mppi-server did not start")

    @classmethod
    def tearDownClass(cls):
        cls.server.terminate()
        cls.server.wait(timeout=30)
        shutil.rmtree(cls.workdir, ignore_errors=True)

    def test_health_answers_for_the_server_and_each_service(self):
        # grpc.health.v1 by hand (its Python package is not a dependency): HealthCheckRequest is
        # field 1, the service name; the response's field 1 is 1 for SERVING.
        with grpc.insecure_channel(self.address) as channel:
            check = channel.unary_unary("/grpc.health.v1.Health/Check",
                                        request_serializer=lambda name: b"\n" + bytes([len(name)]) + name.encode()
                                        if name else b"", response_deserializer=lambda raw: raw)
            for service in ["", "mppi.v1.ControlService", "mppi.v1.PrimitiveService"]:
                self.assertEqual(check(service, timeout=10), b"\x08\x01", service)
            with self.assertRaises(grpc.RpcError) as unknown:
                check("mppi.v1.NoSuchService", timeout=10)
            self.assertEqual(unknown.exception.code(), grpc.StatusCode.NOT_FOUND)

    def test_a_mission_is_prepared_once(self):
        course = [(4, 0, 5), (7, 3, 5), (5, 7, 6), (1, 7, 6)]
        with mppi_client.Client(self.address) as client:
            first = client.prepare_mission("thesis-sim", (0, 0, 5), course, name="python-course")
            again = client.prepare_mission("thesis-sim", (0, 0, 5), course, name="python-course")
            with self.assertRaises(grpc.RpcError) as bad:
                client.prepare_mission("thesis-sim", (0, 0, 5), course[:2])
        stored = mppi_client.primitives_pb2.MISSION_TRIPLET_STATUS_STORED
        there = mppi_client.primitives_pb2.MISSION_TRIPLET_STATUS_ALREADY_THERE
        self.assertEqual([t.status for t in first.triplets], [stored, stored])
        self.assertEqual([t.status for t in again.triplets], [there, there])
        self.assertEqual([t.primitive_id for t in again.triplets], [t.primitive_id for t in first.triplets])
        self.assertEqual(bad.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("waypoints_m", bad.exception.details())

    def test_capabilities_list_the_presets(self):
        with mppi_client.Client(self.address) as client:
            caps = client.capabilities()
        self.assertIn("thesis-sim", [p.name for p in caps.presets])
        self.assertIn("cpu", caps.backends)

    def test_the_example_flies_every_waypoint(self):
        sys.argv = ["fly_track.py", "--server", self.address]
        self.assertEqual(fly_track.main(), 0)

    def test_a_primitive_comes_back_for_a_triplet(self):
        with mppi_client.Client(self.address) as client:
            r = client.query_primitive("thesis-sim", (0, 0, 5), (4, 0, 5), (6, 3, 5))
        self.assertEqual(r.source, mppi_client.primitives_pb2.PRIMITIVE_SOURCE_BIN)
        self.assertGreater(r.trajectory.primitive_id, 0)
        self.assertEqual(len(r.trajectory.states), 13 * r.trajectory.sample_count)
        self.assertGreater(r.trajectory.sample_count, 10)

    def test_an_update_replaces_the_waypoints_of_a_flying_drone(self):
        with mppi_client.Client(self.address) as client:
            session = client.open_session([(2, 0, 5), (30, 30, 5)], settings={"rollouts": 128})
            state, t, mass, dt = mppi_client.State(position=(0, 0, 5)), 0.0, session.accepted.model.mass_kg, 0.01
            for _ in range(300):
                command = session.step(state, stamp_s=t)
                if command.waypoints_passed >= 1:
                    break
                state, t = fly_track.simulate(state, command, mass, dt), t + dt
            self.assertEqual(command.waypoints_passed, 1)
            ack = session.update(waypoints=[(2, 3, 5)], cylinders=[], reference_speed_m_s=3.0)
            self.assertEqual([(w.x, w.y, w.z) for w in ack.waypoints_m], [(2, 0, 5), (2, 3, 5)])
            self.assertEqual(ack.waypoints_passed, 1)
            self.assertAlmostEqual(ack.settings.reference_speed_m_s, 3.0)
            for _ in range(1500):
                command = session.step(state, stamp_s=t)
                if command.track_complete:
                    break
                state, t = fly_track.simulate(state, command, mass, dt), t + dt
            self.assertTrue(command.track_complete)
            self.assertEqual(command.waypoints_passed, 2)
            with self.assertRaises(grpc.RpcError) as caught:
                session.update(waypoints=[])  # REPLACE with nothing
            self.assertEqual(caught.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)

    def test_an_unknown_setting_is_named(self):
        with mppi_client.Client(self.address) as client:
            with self.assertRaisesRegex(ValueError, "no setting 'rolouts'"):
                client.open_session([(1, 0, 5)], settings={"rolouts": 10})

    def test_a_bad_waypoint_is_invalid_argument_naming_it(self):
        with mppi_client.Client(self.address) as client:
            with self.assertRaises(grpc.RpcError) as caught:
                client.open_session([(1, 0, 5), (math.nan, 0, 5)])
        self.assertEqual(caught.exception.code(), grpc.StatusCode.INVALID_ARGUMENT)
        self.assertIn("waypoints_m[1]", caught.exception.details())


if __name__ == "__main__":
    unittest.main(argv=sys.argv[:1], verbosity=2)
