"""read_log against pyulog on the public PX4 sample log (skipped when the datasets are absent),
and its errors on files the test makes. Tolerance: the gyro values exact (both widen the logged
float32); the times to 1 ulp (µs to s is one rounded operation, done differently)."""

import os
import pathlib

import numpy as np
import pytest

import gyroaid

ROOT = pathlib.Path(__file__).resolve().parents[3]


def dataset(rel):
    base = os.environ.get("GYROAID_DATA") or str(ROOT.parent / "shared" / "data")
    path = pathlib.Path(base) / rel
    if not path.exists():
        pytest.skip(f"{path} not found (the datasets are not in the repository; set GYROAID_DATA)")
    return path


def test_ulog_gyro_matches_pyulog():
    pyulog = pytest.importorskip("pyulog")
    path = dataset("px4-ulog-sample/sample.ulg")
    t = gyroaid.read_log(path, fields=["gyro_rad[0..2]"], topic="sensor_combined")
    ref = pyulog.ULog(str(path), ["sensor_combined"]).get_dataset("sensor_combined")
    assert t["units"]["gyro_rad[0]"] == "rad/s"
    np.testing.assert_allclose(t["time_s"], ref.data["timestamp"] * 1e-6, rtol=2.3e-16, atol=0)
    for i in range(3):
        np.testing.assert_array_equal(t["columns"][f"gyro_rad[{i}]"], ref.data[f"gyro_rad[{i}]"])
    # The sample has logger dropouts (data PX4 reports lost), no damage of the file.
    assert "corrupt" not in t["damage"] and "dropout" in t["damage"], t["damage"]


def test_unreadable_files_raise_value_error_naming_the_file(tmp_path):
    missing = tmp_path / "missing.ulg"
    with pytest.raises(ValueError, match="missing.ulg"):
        gyroaid.read_log(missing)
    junk = tmp_path / "junk.bin"
    junk.write_bytes(b"not a flight log\n" * 10)
    with pytest.raises(ValueError, match="junk.bin"):
        gyroaid.read_log(junk)
    with pytest.raises(ValueError, match="`scaling` must be one of si, as_logged"):
        gyroaid.read_log(junk, scaling="raw")


def test_csv_matches_pandas(tmp_path):
    pd = pytest.importorskip("pandas")
    path = tmp_path / "log.csv"
    rng = np.random.default_rng(7)
    n = 500
    frame = pd.DataFrame(
        {
            "t[s]": np.arange(n) / 400.0,
            "gyro_x[deg/s]": rng.normal(0.0, 3.0, n),
            "acc_z[m/s^2]": 9.8 + rng.normal(0.0, 0.01, n),
            "flag": rng.integers(0, 2, n),
        }
    )
    frame.to_csv(path, index=False, float_format="%.17g")
    ref = pd.read_csv(path, float_precision="round_trip")
    t = gyroaid.read_log(path)
    assert list(t["columns"]) == ["gyro_x[deg/s]", "acc_z[m/s^2]", "flag"]
    assert t["units"] == {"gyro_x[deg/s]": "rad/s", "acc_z[m/s^2]": "m/s^2", "flag": "1"}
    # Exact: both parse the same 17-digit decimals correctly rounded; deg to rad is one
    # multiplication by pi/180 in both.
    np.testing.assert_array_equal(t["time_s"], ref["t[s]"].to_numpy())
    np.testing.assert_array_equal(
        t["columns"]["gyro_x[deg/s]"], ref["gyro_x[deg/s]"].to_numpy() * (np.pi / 180.0)
    )
    np.testing.assert_array_equal(t["columns"]["acc_z[m/s^2]"], ref["acc_z[m/s^2]"].to_numpy())
    np.testing.assert_array_equal(t["columns"]["flag"], ref["flag"].to_numpy(dtype=float))
    raw = gyroaid.read_log(path, fields=["gyro_x[deg/s]"], scaling="as_logged")
    np.testing.assert_allclose(
        raw["columns"]["gyro_x[deg/s]"], ref["gyro_x[deg/s]"].to_numpy(), rtol=4.5e-16, atol=0
    )
    assert raw["units"]["gyro_x[deg/s]"] == "deg/s"


def test_csv_errors_name_file_line_and_column(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text("t[s],x[deg/s]\n0,1\n0.01,abc\n")
    with pytest.raises(ValueError, match=r"bad.csv:3:2 \(x\[deg/s\]\): expected a number"):
        gyroaid.read_log(path)
    with pytest.raises(ValueError, match="this file is CSV"):
        gyroaid.read_log(path, topic="sensor_combined")
