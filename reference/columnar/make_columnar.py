"""Golden columnar logs for gyroaid-logs' Parquet, Arrow IPC and .npy readers.

Run in the project's Python environment (pyarrow, numpy):

    python reference/columnar/make_columnar.py

Writes, beside this script, small files as pyarrow and numpy write them by default, and
`expected.json` with the values they hold (f32 values widened exactly to f64, nulls as null,
timestamps as seconds since the column's first stamp; numbers as their shortest round-trip
digits in strings), which the Rust tests compare with exact
equality (tolerance 0: the readers only widen and divide a µs count by 10^6).

- units.parquet: snappy (pyarrow's default), two row groups of 100 rows; t[s] by metadata,
  gyro_x f32 with unit deg/s in the field metadata, gyro_y f64 rad/s with 3 nulls,
  acc_z[m/s^2] unit in the name, count int32 without a unit, label strings.
- stamps.feather: Feather v2 (LZ4, pyarrow's default), a timestamp[us] column `time` at
  1 kHz starting 2024-05-01T12:00:00Z, gyro int16 in deg/s (metadata), temp f32 with a null.
- stamps.arrows: the same table as an Arrow IPC stream (uncompressed), two batches.
- structured.npy: a 1-D structured array, fields t[s] <f8, gyro_x[deg/s] <f4, n <i2.
- plain.npy: a 2-D <f8 array 40 × 3 (columns 1, 2, 3); plain_fortran.npy the same
  Fortran-ordered; big_endian.npy a 1-D >f8 array.
"""

import json
import pathlib

import numpy as np
import pyarrow as pa
import pyarrow.feather as feather
import pyarrow.ipc as ipc
import pyarrow.parquet as pq

HERE = pathlib.Path(__file__).resolve().parent


def floats(a):
    """Values as repr strings (shortest round-trip digits): a JSON number would be parsed by
    serde_json's fast path, which may be 1 ulp off; the test parses these with str::parse."""
    out = []
    for v in a:
        if v is None or (isinstance(v, float) and np.isnan(v)):
            out.append(None)
        else:
            out.append(repr(float(v)))
    return out


def main():
    rng = np.random.default_rng(18)
    expected = {
        "versions": {"pyarrow": pa.__version__, "numpy": np.__version__},
    }

    # Parquet with units in the field metadata and in a name.
    n = 200
    t = np.arange(n) / 500.0
    gyro_x = rng.normal(0.0, 3.0, n).astype(np.float32)
    gyro_y = rng.normal(0.0, 0.05, n)
    gyro_y_null = [None if i in (7, 120, 121) else float(v) for i, v in enumerate(gyro_y)]
    acc_z = 9.80665 + rng.normal(0.0, 0.01, n)
    count = np.arange(n, dtype=np.int32) * 3 - 100
    schema = pa.schema(
        [
            pa.field("t", pa.float64(), metadata={"unit": "s"}),
            pa.field("gyro_x", pa.float32(), metadata={"unit": "deg/s"}),
            pa.field("gyro_y", pa.float64(), metadata={"unit": "rad/s"}),
            pa.field("acc_z[m/s^2]", pa.float64()),
            pa.field("count", pa.int32()),
            pa.field("label", pa.string()),
        ]
    )
    table = pa.table(
        [t, gyro_x, pa.array(gyro_y_null, pa.float64()), acc_z, count, [f"s{i}" for i in range(n)]],
        schema=schema,
    )
    pq.write_table(table, HERE / "units.parquet", row_group_size=100)
    expected["units.parquet"] = {
        "t": floats(t),
        "gyro_x": floats(gyro_x.astype(np.float64)),
        "gyro_y": floats(gyro_y_null),
        "acc_z": floats(acc_z),
        "count": floats(count),
        "null_rows": [7, 120, 121],
    }

    # Feather v2 with µs timestamps, an int16 and an f32 with a null; and the same as a stream.
    m = 300
    start_us = 1714564800 * 1_000_000
    stamps = start_us + np.arange(m, dtype=np.int64) * 1000
    gyro = rng.integers(-2000, 2000, m).astype(np.int16)
    temp = rng.normal(25.0, 0.1, m).astype(np.float32)
    temp_null = [None if i == 150 else float(v) for i, v in enumerate(temp)]
    schema = pa.schema(
        [
            pa.field("time", pa.timestamp("us", tz="UTC")),
            pa.field("gyro", pa.int16(), metadata={"unit": "deg/s"}),
            pa.field("temp", pa.float32()),
        ]
    )
    table = pa.table(
        [pa.array(stamps, pa.timestamp("us", tz="UTC")), gyro, pa.array(temp_null, pa.float32())],
        schema=schema,
    )
    feather.write_feather(table, HERE / "stamps.feather")
    with ipc.new_stream(HERE / "stamps.arrows", schema) as w:
        for batch in table.to_batches(max_chunksize=128):
            w.write_batch(batch)
    expected["stamps.feather"] = {
        "time": floats([(s - start_us) / 1e6 for s in stamps]),
        "gyro": floats(gyro),
        "temp": floats(temp_null),
        "null_rows": [150],
    }

    # numpy: structured, plain 2-D (C and Fortran order), big-endian 1-D.
    k = 50
    rec = np.zeros(k, dtype=[("t[s]", "<f8"), ("gyro_x[deg/s]", "<f4"), ("n", "<i2")])
    rec["t[s]"] = np.arange(k) / 100.0
    rec["gyro_x[deg/s]"] = rng.normal(0.0, 2.0, k).astype(np.float32)
    rec["n"] = np.arange(k, dtype=np.int16) - 25
    np.save(HERE / "structured.npy", rec)
    expected["structured.npy"] = {
        "t": floats(rec["t[s]"]),
        "gyro_x": floats(rec["gyro_x[deg/s]"].astype(np.float64)),
        "n": floats(rec["n"]),
    }
    plain = np.column_stack([np.arange(40) / 200.0, rng.normal(0, 1, 40), rng.normal(0, 1, 40)])
    np.save(HERE / "plain.npy", plain)
    np.save(HERE / "plain_fortran.npy", np.asfortranarray(plain))
    np.save(HERE / "big_endian.npy", plain[:, 1].astype(">f8"))
    expected["plain.npy"] = {"columns": [floats(plain[:, j]) for j in range(3)]}

    (HERE / "expected.json").write_text(json.dumps(expected, indent=1) + "\n")


if __name__ == "__main__":
    main()
