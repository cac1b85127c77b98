"""The example diagram with a sensor latency (transport_delay), a motor curve read from CSV
(lookup_1d) and a disturbance replayed from a measurement (from_file):
diagrams/fig5_sensor_delay_motor_curve.json, checked against the files themselves, read
here with pandas and numpy, and against the undelayed signals."""
import numpy as np
import pandas
import pytest

import blocksim
from conftest import SOURCE, FIG5

EXAMPLE = SOURCE / "diagrams" / "fig5_sensor_delay_motor_curve.json"
DATA = SOURCE / "diagrams" / "data"


@pytest.fixture(scope="module")
def run():
    r = blocksim.load(EXAMPLE).run()  # rows every 1e-4 s, the sensor's latency
    assert r.complete, r.reason
    return r


def test_the_disturbance_is_the_measurement_replayed(run):
    m = pandas.read_csv(DATA / "disturbance_measured.csv", comment="#")
    t, d = run.t, run["disturbance.y"]
    rows = run.event == 0
    # Linear between the measurement's rows: constant between its jumps.
    for j, col in enumerate(["d1", "d2"]):
        expected = np.where((t >= 0.5) & (t < 4.0), 10.0, 0.0)
        assert np.array_equal(d[rows, j], expected[rows])
        assert m[col].max() == 10.0
    # Each jump a time event: the rows just before and after it.
    for tj, before, after in [(0.5, 0.0, 10.0), (4.0, 10.0, 0.0)]:
        at = np.abs(t - tj) < 1e-12
        assert d[at & (run.event == 1), 0].tolist() == [before] and d[at & (run.event == 2), 0].tolist() == [after]


def test_the_torques_pass_the_motor_curve(run):
    curve = pandas.read_csv(DATA / "motor_torque_curve.csv", comment="#")
    rows = run.event == 0
    u, y = run["controller/saturation.y"][rows], run["motor.y"][rows]
    for j in range(2):
        assert np.max(np.abs(y[:, j] - np.interp(u[:, j], curve["commanded"], curve["delivered"]))) < 1e-9
    assert np.max(np.abs(u)) == 500.0 and np.min(np.abs(y[np.abs(u) == 500.0])) == 470.0  # 6 % short there


def test_the_controller_sees_the_angles_a_tenth_of_a_millisecond_late(run):
    rows = np.nonzero(run.event == 0)[0]
    rows = rows[(rows > 0) & (run.event[rows - 1] == 0)]  # a row and the one before it, 1e-4 s apart
    assert np.allclose(run.t[rows] - run.t[rows - 1], 1e-4, rtol=1e-6)
    assert np.max(np.abs(run["sensor.y"][rows] - run["plant.y"][rows - 1])) < 1e-9
    assert np.all(run["sensor.y"][run.t < 1e-4] == 0.0)  # its initial value


def test_the_loop_tracks_with_the_latency_and_the_motor_curve(run):
    """After 1 s the error is the latency's: the reference moves about 1 rad/s, so
    |e| ~ 1e-4 rad (figure 5 without them: under 1e-5)."""
    fig5 = blocksim.load(FIG5).run(output_interval=1e-3)
    late, late5 = run.t > 1.0, fig5.t > 1.0
    e, e5 = np.abs(run["tracking_error.y"][late]).max(), np.abs(fig5["tracking_error.y"][late5]).max()
    assert e5 < 1e-5 and 5e-5 < e < 2e-4, (e, e5)
