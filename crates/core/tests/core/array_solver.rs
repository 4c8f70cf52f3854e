//! The accelerometer-array solver against an independent closed form of rigid-body kinematics:
//! the specific force at `r` is `a0 + α×r + ω×(ω×r) − g`, written out here with the testkit's
//! vector oracles. Tolerance 1e-9 rad/s² on α (the bound); readings are noise-free.

use gyroaid_core::Axis;
use gyroaid_core::Error;
use gyroaid_core::accel::{AccelArray, AccelMount, Triangle};
use gyroaid_testkit::oracle::{cross, dot};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn add(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn unit(v: [f64; 3]) -> [f64; 3] {
    let n = dot(v, v).sqrt();
    [v[0] / n, v[1] / n, v[2] / n]
}

/// Reading of an accelerometer at `r` along unit `u` (the closed form).
fn reading(
    m: &AccelMount<f64>,
    alpha: [f64; 3],
    omega: [f64; 3],
    a0: [f64; 3],
    g: [f64; 3],
) -> f64 {
    let r = m.position_m;
    let f = add(add(a0, cross(alpha, r)), cross(omega, cross(omega, r)));
    dot(unit(m.axis), [f[0] - g[0], f[1] - g[1], f[2] - g[2]])
}

fn random_state(rng: &mut ChaCha8Rng) -> ([f64; 3], [f64; 3], [f64; 3], [f64; 3]) {
    let mut v = |s: f64| {
        [
            rng.random_range(-s..s),
            rng.random_range(-s..s),
            rng.random_range(-s..s),
        ]
    };
    let alpha = v(50.0); // rad/s²
    let omega = v(10.0); // rad/s: centripetal terms of order ω²r
    let a0 = v(20.0); // m/s²
    let mut g = v(1.0);
    let n = dot(g, g).sqrt();
    g = g.map(|x| -9.80665 * x / n);
    (alpha, omega, a0, g)
}

fn check(mounts: &[AccelMount<f64>], axes: &[Axis], what: &str) {
    let array = AccelArray::<f64, 32>::new(mounts, axes).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut worst = 0.0f64;
    for _ in 0..1000 {
        let (mut alpha, omega, a0, g) = random_state(&mut rng);
        for a in Axis::ALL {
            if !array.resolves()[a.index()] {
                alpha[a.index()] = 0.0; // an axis the layout does not see cannot be checked
            }
        }
        let readings: Vec<f64> = mounts
            .iter()
            .map(|m| reading(m, alpha, omega, a0, g))
            .collect();
        let sol = array.solve(&readings, omega).unwrap();
        for a in axes {
            worst = worst.max((sol.angular_accel_rad_s2[a.index()] - alpha[a.index()]).abs());
        }
    }
    assert!(worst <= 1e-9, "{what}: worst α error {worst:e} rad/s²");
}

#[test]
fn triangle_while_rotating() {
    // All axes along z: the array resolves αx and αy (and the z specific force).
    let t = Triangle::<f64>::new(0.10, 0.10).unwrap();
    check(&t.mounts(), &[Axis::X, Axis::Y], "triangle");
}

#[test]
fn triangle_equations_agree_with_array_when_not_rotating() {
    // Eqs. 13–14 are the array solution with ω = 0 for the documented geometry.
    let t = Triangle::<f64>::new(0.08, 0.12).unwrap();
    let mounts = t.mounts();
    let alpha = [3.0, -7.0, 0.0];
    let r: Vec<f64> = mounts
        .iter()
        .map(|m| reading(m, alpha, [0.0; 3], [1.0, 2.0, 3.0], [0.0, 0.0, -9.8]))
        .collect();
    let [ax, ay] = t.angular_accel_rad_s2(r[0], r[1], r[2]);
    assert!(
        (ax - 3.0).abs() < 1e-12 && (ay + 7.0).abs() < 1e-12,
        "{ax} {ay}"
    );
}

#[test]
fn six_accelerometers_general_layout() {
    // Two tangential accelerometers at each of three points on the axes (the minimum: six
    // readings for six unknowns).
    let l = 0.05;
    let mounts = [
        ([l, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([l, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, l, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, l, 0.0], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, l], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, l], [0.0, 1.0, 0.0]),
    ]
    .map(|(p, u)| AccelMount {
        position_m: p,
        axis: u,
    });
    check(
        &mounts,
        &[Axis::X, Axis::Y, Axis::Z],
        "6-accelerometer cube",
    );
}

#[test]
fn eight_accelerometers_random_layout() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let mounts: Vec<AccelMount<f64>> = (0..8)
        .map(|_| AccelMount {
            position_m: [0.0; 3].map(|_| rng.random_range(-0.1..0.1)),
            axis: [0.0; 3].map(|_| rng.random_range(-1.0..1.0)),
        })
        .collect();
    check(
        &mounts,
        &[Axis::X, Axis::Y, Axis::Z],
        "8 random accelerometers",
    );
}

#[test]
fn eight_triads_like_mimu4444() {
    // Eight 3-axis accelerometers on a ±9.45 mm grid with ±1 mm in z: 24 single axes.
    let mut mounts = Vec::new();
    for (i, (x, y)) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .iter()
        .enumerate()
    {
        for z in [1.0, -1.0] {
            let p = [x * 9.45e-3, y * 9.45e-3, z * 1e-3 + i as f64 * 1e-4];
            for u in [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]] {
                mounts.push(AccelMount {
                    position_m: p,
                    axis: u,
                });
            }
        }
    }
    check(&mounts, &[Axis::X, Axis::Y, Axis::Z], "8 triads");
}

#[test]
fn degenerate_layouts_name_the_axis() {
    // Every accelerometer on one line along x, axes along z: αx is invisible.
    let line: Vec<AccelMount<f64>> = [-0.1, 0.0, 0.1]
        .iter()
        .map(|&x| AccelMount {
            position_m: [x, 0.0, 0.0],
            axis: [0.0, 0.0, 1.0],
        })
        .collect();
    assert_eq!(
        AccelArray::<f64, 8>::new(&line, &[Axis::X, Axis::Y]).unwrap_err(),
        Error::UnresolvableAxis { axis: Axis::X }
    );
    // Tangential pair that sees αz but cannot tell it from a y translation: both at the same x.
    let confused = [
        AccelMount {
            position_m: [0.1, 0.0, 0.0],
            axis: [0.0, 1.0, 0.0],
        },
        AccelMount {
            position_m: [0.1, 0.0, 0.5],
            axis: [0.0, 1.0, 0.0],
        },
    ];
    assert_eq!(
        AccelArray::<f64, 8>::new(&confused, &[Axis::Z]).unwrap_err(),
        Error::UnresolvableAxis { axis: Axis::Z }
    );
    // Six tangential accelerometers on opposite cube faces arranged so that the sum of the
    // three α columns equals the sum of the three translation columns: rank 5.
    let l = 0.05;
    let cube = [
        ([l, 0.0, 0.0], [0.0, 1.0, 0.0]),
        ([-l, 0.0, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, l, 0.0], [0.0, 0.0, 1.0]),
        ([0.0, -l, 0.0], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, l], [1.0, 0.0, 0.0]),
        ([0.0, 0.0, -l], [0.0, 1.0, 0.0]),
    ]
    .map(|(p, u)| AccelMount {
        position_m: p,
        axis: u,
    });
    assert_eq!(
        AccelArray::<f64, 8>::new(&cube, &[Axis::X, Axis::Y, Axis::Z]).unwrap_err(),
        Error::UnresolvableAxis { axis: Axis::Z }
    );
    let zero_axis = [AccelMount {
        position_m: [0.0; 3],
        axis: [0.0; 3],
    }];
    assert_eq!(
        AccelArray::<f64, 8>::new(&zero_axis, &[Axis::Z]).unwrap_err(),
        Error::ZeroSensitiveAxis { accelerometer: 0 }
    );
    // Wrong number of readings at run time is an error, not a panic.
    let t = AccelArray::<f64, 8>::from_triangle(0.1, 0.1).unwrap();
    assert!(matches!(
        t.solve(&[0.0; 2], [0.0; 3]),
        Err(Error::LengthMismatch { .. })
    ));
}

#[test]
fn f32_solver_agrees_with_f64() {
    let t64 = AccelArray::<f64, 4>::from_triangle(0.1, 0.1).unwrap();
    let t32 = AccelArray::<f32, 4>::from_triangle(0.1, 0.1).unwrap();
    let readings = [9.81, 9.80, 9.79];
    let omega = [0.5, -0.3, 0.2];
    let a = t64.solve(&readings, omega).unwrap();
    let b = t32
        .solve(&readings.map(|v| v as f32), omega.map(|v| v as f32))
        .unwrap();
    for k in 0..2 {
        // Differences of 1 g readings over 0.1 m: f32 resolves about 1e-6 × 9.81 / 0.1.
        assert!((a.angular_accel_rad_s2[k] - f64::from(b.angular_accel_rad_s2[k])).abs() < 2e-4);
    }
}

#[test]
fn solution_variance_of_a_triangle_is_the_pair_formula() {
    // (σ1² + σ2²)/L² for each axis (paper eq. 11 with independent noise).
    let t = AccelArray::<f64, 4>::from_triangle(0.1, 0.2).unwrap();
    let v = t.angular_accel_variance(&[1e-6, 2e-6, 4e-6]).unwrap();
    assert!((v[0] - 3e-6 / 0.01).abs() < 1e-15, "{v:?}");
    assert!((v[1] - 6e-6 / 0.04).abs() < 1e-15, "{v:?}");
    assert_eq!(v[2], 0.0);
}
