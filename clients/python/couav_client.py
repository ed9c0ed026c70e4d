"""A Python client of couav's control plane (idl/control.proto, docs/INTERFACES.md "RPCs"):
start a run on fleet_sim, watch it, and read its metrics from the collector as a table.

The gRPC stubs (control_pb2.py, control_pb2_grpc.py) are generated at build time into
<build>/clients/python (idl/CMakeLists.txt); this module finds them there, or in
$COUAV_PYTHON_STUBS. Debian's python3-grpcio and python3-protobuf only.

Every call has a deadline; a refused one raises CouavError with the gRPC code and the
server's message (which names the field or participant at fault). With a keystore folder
(`couav security init DIR`) the channels speak mutual TLS with the ctl identity, as
`couav ctl --tls DIR` does.
"""
import os
import sys

_HERE = os.path.dirname(os.path.abspath(__file__))
_STUBS = os.environ.get("COUAV_PYTHON_STUBS") or os.path.join(
    _HERE, "..", "..", "build", "release", "clients", "python")
if not os.path.isfile(os.path.join(_STUBS, "control_pb2.py")):
    raise ImportError(f"couav_client: no generated stubs in {_STUBS} (build the project, or set "
                      "COUAV_PYTHON_STUBS to <build>/clients/python)")
sys.path.insert(0, _STUBS)

import grpc  # noqa: E402
import control_pb2 as pb  # noqa: E402
import control_pb2_grpc as rpc  # noqa: E402



def _default_timeout_s():
    """As `couav ctl`: $COUAV_GRPC_TIMEOUT_MS if it is a positive number of ms, else 5 s."""
    text = os.environ.get("COUAV_GRPC_TIMEOUT_MS", "")
    return int(text) / 1000.0 if text.isdigit() and int(text) > 0 else 5.0


DEFAULT_TIMEOUT_S = _default_timeout_s()  # a sanitized server needs longer
START_TIMEOUT_S = max(DEFAULT_TIMEOUT_S, 45.0)  # Start waits for the participants (SERVICES.md)
WATCH_STREAM_S = 60.0    # a watch stream is opened again after this long
OVER = (pb.RUN_STATE_DONE, pb.RUN_STATE_FAILED, pb.RUN_STATE_IDLE)


class CouavError(RuntimeError):
    """A call the server refused, or a run that failed."""


def channel(target, tls=None, identity="ctl"):
    """A channel to one service's control API ("HOST:PORT"); with `tls` (a keystore folder),
    mutual TLS with the enclave of `identity`."""
    if not tls:
        return grpc.insecure_channel(target)
    enclave = os.path.join(tls, "enclaves", identity)
    def read(name):
        with open(os.path.join(enclave, name), "rb") as f:
            return f.read()
    credentials = grpc.ssl_channel_credentials(root_certificates=read("identity_ca.cert.pem"),
                                               private_key=read("key.pem"),
                                               certificate_chain=read("cert.pem"))
    return grpc.secure_channel(target, credentials)


def _call(method, request, timeout=DEFAULT_TIMEOUT_S):
    try:
        return method(request, timeout=timeout)
    except grpc.RpcError as e:
        raise CouavError(f"{e.code().name}: {e.details()}") from None


class Fleet:
    """fleet_sim's RunControl."""

    def __init__(self, target, tls=None):
        self.stub = rpc.RunControlStub(channel(target, tls))

    def start(self, method, episodes=0, eval_episodes=1, seed=0, run_id="", eval_seed=0):
        """Starts a run (checked against its participants) and returns its id; a Start
        repeated with the same run id and request returns the same run."""
        request = pb.StartRequest(run_id=run_id, method=method, episodes=episodes,
                                  eval_episodes=eval_episodes, seed=seed, eval_seed=eval_seed)
        return _call(self.stub.Start, request, START_TIMEOUT_S).run_id

    def status(self):
        return _call(self.stub.Status, pb.StatusRequest())

    def stop(self, run_id=""):
        return _call(self.stub.Stop, pb.StopRequest(run_id=run_id))

    def watch(self, run_id="", min_interval_ms=250):
        """Yields every status WatchStatus streams for `run_id` ("" the current run) until the
        run is over (the last one yielded is DONE, FAILED or IDLE)."""
        request = pb.WatchStatusRequest(run_id=run_id, min_interval_ms=min_interval_ms)
        while True:
            last = None
            try:
                for status in self.stub.WatchStatus(request, timeout=WATCH_STREAM_S):
                    last = status
                    yield status
                if last is not None:
                    return
                raise CouavError("WatchStatus: the stream ended without a status")
            except grpc.RpcError as e:
                if e.code() != grpc.StatusCode.DEADLINE_EXCEEDED:
                    raise CouavError(f"{e.code().name}: {e.details()}") from None
                # opened again: the server sends the current status first

    def wait(self, run_id="", on_status=None):
        """Watches the run until it is over; returns its last status, raises CouavError if
        it failed."""
        last = None
        for status in self.watch(run_id):
            if on_status:
                on_status(status)
            last = status
        if last.state == pb.RUN_STATE_FAILED:
            raise CouavError(f"run {last.run_id} failed: {last.message}")
        return last


class Metrics:
    """The metrics collector's MetricsQuery."""

    def __init__(self, target, tls=None):
        self.stub = rpc.MetricsQueryStub(channel(target, tls))

    def count(self, run_id=""):
        return _call(self.stub.Count, pb.CountRequest(run_id=run_id))

    def rows(self, run_id, phase=None, source=pb.METRIC_SOURCE_EPISODE):
        """Every stored row of the run: dicts of the MetricRow fields, phase "train"/"eval"."""
        request = pb.QueryRequest(run_id=run_id, source=source)
        if phase is not None:
            request.phase = pb.PHASE_EVAL if phase == "eval" else pb.PHASE_TRAIN
        reply = _call(self.stub.Query, request)
        return [{"run_id": r.run_id, "method": r.method, "scale": r.scale, "seed": r.seed,
                 "phase": "eval" if r.phase == pb.PHASE_EVAL else "train",
                 "episode": r.episode, "metric": r.metric, "value": r.value}
                for r in reply.rows]

    def table(self, run_id, phase="eval"):
        """The run's round metrics as a table: (metric names, rows), one row per episode of
        `phase`, [episode, value of each metric in that order]."""
        by_episode = {}
        names = []
        for r in self.rows(run_id, phase):
            if r["metric"] not in names:
                names.append(r["metric"])
            by_episode.setdefault(r["episode"], {})[r["metric"]] = r["value"]
        rows = [[e] + [by_episode[e].get(n) for n in names] for e in sorted(by_episode)]
        return names, rows
