//! The discrete dispersion test on Q1 meshes of the unit square and the unit disk.
//!
//! Tolerances. The measured rate is compared with two references:
//! - the exact per-step amplification `ln|ρ_max|/τ` of 2-SBDF for the mode: the run *is* that
//!   recurrence (the mode is an exact discrete eigenvector up to the eigensolver's ~1e-13), so
//!   they agree to round-off amplified by `1/τ` in the rate; the tolerance is `1e-8 (1 + |λ|)`;
//! - `λ(k_h²)` of the continuous dispersion relation: they differ by the scheme's consistency
//!   error, `−τ²λ²(2λ/3 + wᵀKv/wᵀv) + O(τ³)` (module docs of `turing`), so the tolerance is 1.25×
//!   that leading term plus the round-off allowance above. That it is second order is asserted
//!   separately (observed order ≥ 1.8 over τ halvings).

use motile_models::Schnakenberg;
use motile_models::turing::TuringAnalysis;
use motile_models::turing::discrete::{
    DiscreteMode, FitKind, LinearisedSbdf2, ModeContent, ModeRow, disk_mode_content,
    dispersion_table, match_modes, measure_growth, neumann_eigenpairs, rectangle_mode_content,
};
use motile_models::turing::spectrum::{disk_neumann, unit_square_neumann};

use crate::common::{local_q1_mass_stiffness, q1_mass_stiffness, unit_disk, unit_square};

fn schnakenberg(gamma: f64) -> TuringAnalysis {
    let k = Schnakenberg::with_gamma(gamma);
    TuringAnalysis::of(&k, k.diffusivities(), [1.0, 1.0]).unwrap()
}

fn roundoff_tol(rate: f64) -> f64 {
    1e-8 * (1.0 + rate.abs())
}

/// Every row settled, at its mode's exact 2-SBDF rate to round-off.
fn assert_measures_sbdf2(rows: &[ModeRow]) {
    for r in rows {
        assert!(
            r.measured.settled
                && (r.measured.rate - r.rate_sbdf2).abs() <= roundoff_tol(r.rate_sbdf2),
            "mode {}: measured {} vs 2-SBDF {} ({:?})",
            r.index,
            r.measured.rate,
            r.rate_sbdf2,
            r.measured
        );
    }
}

fn check_rows(an: &TuringAnalysis, rows: &[ModeRow], tau: f64) {
    for r in rows {
        let rel = |x: f64, y: f64| (x - y).abs() / y.abs();
        assert_eq!(r.rel_diff_theory, rel(r.measured.rate, r.rate_theory));
        assert_eq!(r.rel_diff_sbdf2, rel(r.measured.rate, r.rate_sbdf2));
        assert_eq!(r.unstable, r.rate_theory > 0.0);
        let lead = an
            .sbdf2_leading_error(r.k2_h, tau)
            .unwrap()
            .map_or(0.0, |c| c.re.abs());
        let d_scheme = (r.measured.rate - r.rate_sbdf2).abs();
        let d_theory = (r.measured.rate - r.rate_theory).abs();
        assert!(
            d_scheme <= roundoff_tol(r.rate_sbdf2),
            "mode {}: measured {} vs 2-SBDF {}",
            r.index,
            r.measured.rate,
            r.rate_sbdf2
        );
        assert!(
            d_theory <= 1.25 * lead + roundoff_tol(r.rate_theory),
            "mode {}: measured {} vs theory {} (lead {lead})",
            r.index,
            r.measured.rate,
            r.rate_theory
        );
    }
}

#[test]
fn fem_matrices_match_an_independent_assembly() {
    for mesh in [unit_square(5), unit_disk(2)] {
        let (m, a) = q1_mass_stiffness(&mesh);
        let (ml, al) = local_q1_mass_stiffness(&mesh);
        for (x, y) in [(&m, &ml), (&a, &al)] {
            let (dx, dy) = (x.as_ref().to_dense(), y.as_ref().to_dense());
            let mut diff = 0.0_f64;
            for j in 0..dx.ncols() {
                for i in 0..dx.nrows() {
                    diff = diff.max((dx[(i, j)] - dy[(i, j)]).abs());
                }
            }
            assert!(diff < 1e-13, "{diff}");
        }
        // M sums to the area, A annihilates constants.
        let area: f64 = m.val().iter().sum();
        assert!((area - mesh.area()).abs() < 1e-12);
    }
}

#[test]
fn square_eigenvalues_converge_at_second_order() {
    let exact = unit_square_neumann(8);
    let mut prev: Option<Vec<f64>> = None;
    for nx in [8, 16, 32] {
        let (m, a) = q1_mass_stiffness(&unit_square(nx));
        let modes = neumann_eigenpairs(&m, &a, 8).unwrap();
        assert!(modes[0].k2.abs() < 1e-10);
        // M-orthonormal.
        let mx: Vec<f64> = {
            let mut out = vec![0.0; m.nrows()];
            for t in m.as_ref().triplet_iter() {
                out[t.row] += t.val * modes[1].vector[t.col];
            }
            out
        };
        for (k, md) in modes.iter().enumerate() {
            let d: f64 = mx.iter().zip(&md.vector).map(|(x, y)| x * y).sum();
            assert!(
                (d - f64::from(u8::from(k == 1))).abs() < 1e-10,
                "x_{k}ᵀ M x_1 = {d}"
            );
        }
        let errs: Vec<f64> = modes
            .iter()
            .zip(&exact)
            .skip(1)
            .map(|(h, e)| h.k2 - e.k2)
            .collect();
        // Conforming Rayleigh–Ritz on the exact domain: upper bounds.
        assert!(errs.iter().all(|e| *e > 0.0), "{errs:?}");
        if let Some(p) = prev {
            for (e, pe) in errs.iter().zip(&p) {
                let order = (pe / e).log2();
                assert!(order > 1.9, "nx = {nx}: order {order}");
            }
        }
        prev = Some(errs);
    }
}

#[test]
fn disk_eigenvalues_converge_to_bessel_zeros() {
    let exact = disk_neumann(1.0, 8).unwrap();
    let mut prev: Option<Vec<f64>> = None;
    for r in [2, 3, 4] {
        let (m, a) = q1_mass_stiffness(&unit_disk(r));
        let modes = neumann_eigenpairs(&m, &a, 8).unwrap();
        let errs: Vec<f64> = modes
            .iter()
            .zip(&exact)
            .skip(1)
            .map(|(h, e)| (h.k2 - e.k2).abs() / e.k2)
            .collect();
        if let Some(p) = prev {
            for (k, (e, pe)) in errs.iter().zip(&p).enumerate() {
                let order = (pe / e).log2();
                assert!(
                    order > 1.8,
                    "r = {r}, mode {}: order {order} ({pe} -> {e})",
                    k + 1
                );
            }
        }
        if r == 4 {
            assert!(errs.iter().all(|e| *e < 1e-2), "{errs:?}");
        }
        prev = Some(errs);
    }
}

#[test]
fn square_dispersion_agreement() {
    let an = schnakenberg(29.0);
    let (m, a) = q1_mass_stiffness(&unit_square(16));
    let modes = neumann_eigenpairs(&m, &a, 10).unwrap();
    let exact: Vec<f64> = unit_square_neumann(10).iter().map(|e| e.k2).collect();
    let tau = 1e-3;
    let scheme = LinearisedSbdf2::new(&an, &m, &a, tau).unwrap();
    let rows = dispersion_table(&scheme, &modes, Some(&exact), 400, 1e-6).unwrap();
    check_rows(&an, &rows, tau);
    // Only the (1,0) and (0,1) modes, k² = π² ∈ (5.8, 14.5), grow; 2π² = 19.7 does not.
    let unstable: Vec<usize> = rows
        .iter()
        .filter(|r| r.measured.rate > 0.0)
        .map(|r| r.index)
        .collect();
    assert_eq!(unstable, [1, 2]);
    assert!(rows.iter().all(|r| r.unstable == (r.measured.rate > 0.0)));
    // The homogeneous mode is a stable focus: λ = −2.9 ± 28.85i, measured by the two-term fit.
    assert_eq!(rows[0].measured.fit, FitKind::Matrix);
    assert!(
        rows.iter()
            .all(|r| r.measured.spread <= 1e-10 * (1.0 + r.measured.rate.abs()))
    );
    let rho = an.sbdf2_roots(rows[0].k2_h, tau).unwrap()[0];
    assert!(
        (rows[0].measured.frequency - rho.arg().abs() / tau).abs() < 1e-7,
        "{:?}",
        rows[0].measured
    );
    assert!(
        (rows[0].measured.frequency - 28.854).abs() < 0.05,
        "{:?}",
        rows[0].measured
    );
    // At τ = 1e-3 the unstable modes agree with λ(k_h²) to 4e-6 relative.
    assert!(
        rows[1].rel_diff_theory < 1e-5 && rows[2].rel_diff_theory < 1e-5,
        "{rows:#?}"
    );
}

#[test]
fn disk_dispersion_agreement_and_the_unstable_m2_pair() {
    let an = schnakenberg(29.0);
    let (m, a) = q1_mass_stiffness(&unit_disk(3));
    let count = 12;
    let modes = neumann_eigenpairs(&m, &a, count).unwrap();
    let exact = disk_neumann(1.0, count).unwrap();
    let k2: Vec<f64> = exact.iter().map(|e| e.k2).collect();
    let tau = 1e-3;
    let scheme = LinearisedSbdf2::new(&an, &m, &a, tau).unwrap();
    let rows = dispersion_table(&scheme, &modes, Some(&k2), 400, 1e-6).unwrap();
    check_rows(&an, &rows, tau);
    // Exactly the m = 2 pair (indices 3, 4) is unstable, with the exact j'_{m,n} ...
    let by_exact: Vec<usize> = (0..count)
        .filter(|&i| an.growth_rate(k2[i]) > 0.0)
        .collect();
    assert_eq!(by_exact, [3, 4]);
    assert!(exact[3].first == 2 && exact[4].first == 2);
    // ... with k_h² on the mesh, and in the measured runs.
    let by_mesh: Vec<usize> = rows
        .iter()
        .filter(|r| r.unstable)
        .map(|r| r.index)
        .collect();
    assert_eq!(by_mesh, [3, 4]);
    let by_run: Vec<usize> = rows
        .iter()
        .filter(|r| r.measured.rate > 0.0)
        .map(|r| r.index)
        .collect();
    assert_eq!(by_run, [3, 4]);
    // The radial mode j'_{0,1}² = 14.68 stays outside the band edge 14.5 on the mesh too.
    assert!(modes[5].k2 > 14.5 && modes[5].k2 < 15.0, "{}", modes[5].k2);
}

/// Measured rate of `mode` at step `tau` over the time `t_run`.
fn measured(
    an: &TuringAnalysis,
    m: &motile_fem::SparseMatrix,
    a: &motile_fem::SparseMatrix,
    mode: &DiscreteMode,
    tau: f64,
    t_run: f64,
) -> f64 {
    let scheme = LinearisedSbdf2::new(an, m, a, tau).unwrap();
    let steps = (t_run / tau).round() as usize;
    let rate = scheme.measure(mode, steps, 1e-6).unwrap().rate;
    let exact = an.sbdf2_growth_rate(mode.k2, tau).unwrap();
    assert!(
        (rate - exact).abs() <= roundoff_tol(exact),
        "τ = {tau}: {rate} vs {exact}"
    );
    rate
}

#[test]
fn measured_error_shrinks_at_second_order_in_tau() {
    let an = schnakenberg(29.0);
    let (m, a) = q1_mass_stiffness(&unit_square(16));
    let modes = neumann_eigenpairs(&m, &a, 4).unwrap();
    // Modes 0 (stable focus), 1 (unstable) and 3 (stable node, k² ≈ 2π²).
    for k in [0, 1, 3] {
        let theory = an.growth_rate(modes[k].k2);
        let errs: Vec<f64> = [2e-3, 1e-3, 5e-4, 2.5e-4]
            .iter()
            .map(|&tau| (measured(&an, &m, &a, &modes[k], tau, 0.4) - theory).abs())
            .collect();
        for w in errs.windows(2) {
            let order = (w[0] / w[1]).log2();
            assert!(order >= 1.8, "mode {k}: errors {errs:?}, order {order}");
        }
    }
}

/// At τ = 0.05, 2-SBDF makes the homogeneous mode grow (rate ≈ 13.7, theory −2.9): round-off
/// in it must not take over the runs of the other modes, which still measure their own 2-SBDF
/// rate to round-off (before, the m = 2 mode measured 13.73 against its 1.645).
#[test]
fn a_mode_the_scheme_destabilises_does_not_take_over_the_others() {
    let an = schnakenberg(29.0);
    let tau = 0.05;
    assert!(an.sbdf2_growth_rate(0.0, tau).unwrap() > 10.0 && an.growth_rate(0.0) < 0.0);
    let (m, a) = q1_mass_stiffness(&unit_disk(3));
    let modes = neumann_eigenpairs(&m, &a, 6).unwrap();
    let scheme = LinearisedSbdf2::new(&an, &m, &a, tau).unwrap();
    let rows = dispersion_table(&scheme, &modes, None, 400, 1e-6).unwrap();
    assert_measures_sbdf2(&rows);
    // Strongly damped modes (rates down to about −300 on the 16×16 square at τ = 10⁻³) are
    // measured as accurately as the growing ones (before, modes 24–25 measured −314.45 against
    // −317.64: the fastest mode overtook their runs after 65 steps).
    let (m, a) = q1_mass_stiffness(&unit_square(16));
    let modes = neumann_eigenpairs(&m, &a, 30).unwrap();
    let scheme = LinearisedSbdf2::new(&an, &m, &a, 1e-3).unwrap();
    let rows = dispersion_table(&scheme, &modes, None, 400, 1e-6).unwrap();
    assert!(rows[29].rate_sbdf2 < -250.0, "{}", rows[29].rate_sbdf2);
    assert_measures_sbdf2(&rows);
}

#[test]
fn bad_inputs_are_errors() {
    let an = schnakenberg(29.0);
    let (m, a) = q1_mass_stiffness(&unit_square(4));
    let (m2, _) = q1_mass_stiffness(&unit_square(3));
    assert!(neumann_eigenpairs(&m, &a, 26).is_err());
    assert!(neumann_eigenpairs(&m2, &a, 3).is_err());
    assert!(LinearisedSbdf2::new(&an, &m, &a, 0.0).is_err());
    assert!(LinearisedSbdf2::new(&an, &m, &a, 1e-300).is_err());
    assert!(LinearisedSbdf2::new(&an, &m, &a, 1e-9).is_ok());
    let scheme = LinearisedSbdf2::new(&an, &m, &a, 1e-3).unwrap();
    let short = DiscreteMode {
        k2: 0.0,
        vector: vec![1.0; 3],
    };
    assert!(scheme.run(&short, 100, 1e-6).is_err());
    let modes = neumann_eigenpairs(&m, &a, 2).unwrap();
    assert!(scheme.run(&modes[1], 10, 1e-6).is_err());
    assert!(scheme.run(&modes[1], 10_000_001, 1e-6).is_err());
    // measure takes fewer than 40 steps as 40, so only the upper bound is an error, and says so.
    // (A huge count is shown in scientific notation, not in 20 digits.)
    for (steps, shown) in [
        (10_000_001, "10000001"),
        (usize::MAX, "1.8446744073709552e19"),
    ] {
        let err = scheme.measure(&modes[1], steps, 1e-6).unwrap_err();
        assert_eq!(
            err.to_string(),
            format!(
                "invalid parameter steps = {shown}: must be at most 10^7 (fewer than 40 are taken \
                 as 40)"
            )
        );
    }
    assert!(scheme.measure(&modes[1], 10, 1e-6).is_ok());
    let mut traj = scheme.run(&modes[1], 40, 1e-6).unwrap();
    assert!(measure_growth(&traj).is_ok());
    traj.log_norms.truncate(30);
    assert!(measure_growth(&traj).is_err());
}

#[test]
fn unstable_set_on_the_r4_disk_is_the_m2_pair_for_gamma_29() {
    let an = schnakenberg(29.0);
    let (m, a) = q1_mass_stiffness(&unit_disk(4));
    let modes = neumann_eigenpairs(&m, &a, 12).unwrap();
    let exact = disk_neumann(1.0, 12).unwrap();
    let unstable: Vec<usize> = (0..12)
        .filter(|&i| an.growth_rate(modes[i].k2) > 0.0)
        .collect();
    assert_eq!(unstable, [3, 4]);
    assert!(exact[3].first == 2 && exact[4].first == 2);
    // k_h² is within 1 % of j'_{m,n}² at r = 4 for the first eight modes (0.65 % for m = 3);
    // beyond them the m = 4 and (1, 2) pairs (28.28, 28.42) interleave on the mesh.
    for (h, e) in modes.iter().zip(&exact).take(8).skip(1) {
        assert!((h.k2 - e.k2).abs() < 1e-2 * e.k2, "{} vs {}", h.k2, e.k2);
    }
}

#[test]
fn strongly_damped_modes_are_not_swamped_by_growing_ones() {
    // γ = 100, τ = 2e-3 (the thesis' step): the m = 2 modes decay at ≈ −62 while the band
    // (20, 50) holds modes growing at ≈ +5.5; without the projection of every step onto the
    // mode, round-off in the growing modes would take over a long run of a damped one.
    let an = schnakenberg(100.0);
    let (m, a) = q1_mass_stiffness(&unit_disk(3));
    let modes = neumann_eigenpairs(&m, &a, 16).unwrap();
    let tau = 2e-3;
    let scheme = LinearisedSbdf2::new(&an, &m, &a, tau).unwrap();
    let rows = dispersion_table(&scheme, &modes, None, 400, 1e-6).unwrap();
    assert_measures_sbdf2(&rows);
    let growing: Vec<usize> = rows
        .iter()
        .filter(|r| r.measured.rate > 0.0)
        .map(|r| r.index)
        .collect();
    assert_eq!(growing, (8..16).collect::<Vec<_>>());
}

/// On the r = 4 disk the mesh orders the m = 4 pair around the (1, 2) pair (k_h² 28.565,
/// 28.582, 28.582, 28.614): matching by angular content gives each mode its own label and exact
/// k², where matching by position in the sorted lists mislabels modes 9 and 11.
#[test]
fn modes_are_matched_by_their_content() {
    let mesh = unit_disk(4);
    let (m, a) = q1_mass_stiffness(&mesh);
    let modes = neumann_eigenpairs(&m, &a, 12).unwrap();
    let points: Vec<[f64; 2]> = mesh.vertices().iter().map(|p| [p.x, p.y]).collect();
    let w = m.row_sums();
    let content = disk_mode_content(&points, &w, [0.0, 0.0], &modes, 8).unwrap();
    let expected_m = [0, 1, 1, 2, 2, 0, 3, 3, 4, 1, 1, 4];
    let found: Vec<u32> = content
        .iter()
        .map(|c| match c {
            ModeContent::Angular(m) => *m,
            other => panic!("{other:?}"),
        })
        .collect();
    assert_eq!(found, expected_m);
    let exact = disk_neumann(1.0, 40).unwrap();
    let matched = match_modes(&content, &exact, true);
    assert_eq!(matched.len(), modes.len());
    for (i, (h, e)) in modes.iter().zip(&matched).enumerate() {
        let e = e.unwrap_or_else(|| panic!("mode {i} unmatched"));
        assert_eq!(e.first, expected_m[i]);
        // Q1 on r = 4: within 1.5 % (the m = 4 pair is the worst, about 1 %).
        assert!(
            (h.k2 - e.k2).abs() <= 1.5e-2 * e.k2 + 1e-9,
            "mode {i}: {} vs {e:?}",
            h.k2
        );
    }
    // By position, mode 9 (an m = 1 mode) would take the label and k² of the second m = 4.
    assert_eq!((exact[9].first, found[9]), (4, 1));
    // Each exact mode is used once, in order; a content the exact list has no more of is None.
    let few = &exact[..4]; // (0, 0), m = 1 twice, m = 2
    let labels = |v: Vec<Option<motile_models::turing::spectrum::ExactMode>>| -> Vec<_> {
        v.into_iter()
            .map(|e| e.map(|e| (e.first, e.second)))
            .collect()
    };
    let c = [
        ModeContent::Angular(1),
        ModeContent::Angular(0),
        ModeContent::Angular(1),
        ModeContent::Angular(1),
        ModeContent::Angular(7),
    ];
    assert_eq!(
        labels(match_modes(&c, few, true)),
        [Some((1, 1)), Some((0, 0)), Some((1, 1)), None, None]
    );

    // The square: (0, 1) and (1, 0) first, then (1, 1).
    let sq = unit_square(8);
    let (m, a) = q1_mass_stiffness(&sq);
    let modes = neumann_eigenpairs(&m, &a, 4).unwrap();
    let points: Vec<[f64; 2]> = sq.vertices().iter().map(|p| [p.x, p.y]).collect();
    let c =
        rectangle_mode_content(&points, &m.row_sums(), [0.0, 0.0], [1.0, 1.0], &modes, 4).unwrap();
    assert_eq!(
        c,
        [
            ModeContent::Wavenumbers(0, 0),
            ModeContent::Wavenumbers(0, 1),
            ModeContent::Wavenumbers(0, 1),
            ModeContent::Wavenumbers(1, 1)
        ]
    );
    let short = [[0.0, 0.0]];
    assert!(disk_mode_content(&short, &w, [0.0, 0.0], &modes, 2).is_err());
}

/// The content of fields of known angular order, `±r^k cos mθ` and `±r^k sin mθ` about the
/// disk's centre, on a disk centred away from the origin: the order `m`, whatever the sign, the
/// phase and the centre (`r² − 1/2` is `m = 0`).
#[test]
fn disk_content_finds_the_angular_order_of_known_fields() {
    let center = [2.0, -1.0];
    let mesh = motile_mesh::disk(motile_mesh::Point2::new(center[0], center[1]), 1.0, 4).unwrap();
    let (m, _) = q1_mass_stiffness(&mesh);
    let points: Vec<[f64; 2]> = mesh.vertices().iter().map(|p| [p.x, p.y]).collect();
    let field = |f: &dyn Fn(f64, f64) -> f64| DiscreteMode {
        k2: 1.0,
        vector: points
            .iter()
            .map(|p| {
                let (dx, dy) = (p[0] - center[0], p[1] - center[1]);
                f(dx.hypot(dy), dy.atan2(dx))
            })
            .collect(),
    };
    let mut modes = vec![field(&|r, _| r * r - 0.5)];
    let mut want = vec![ModeContent::Angular(0)];
    for order in [1u32, 2, 3, 5] {
        let mf = f64::from(order);
        for sign in [1.0, -1.0] {
            modes.push(field(&move |r, t| sign * r.powi(3) * (mf * t).sin()));
            modes.push(field(&move |r, t| sign * r * r * (mf * t).cos()));
            want.extend([ModeContent::Angular(order); 2]);
        }
    }
    let got = disk_mode_content(&points, &m.row_sums(), center, &modes, 6).unwrap();
    assert_eq!(got, want);
}

#[test]
fn measure_growth_refuses_malformed_trajectories() {
    use motile_models::ModelError;
    use motile_models::turing::discrete::ModeTrajectory;
    let traj = |tau: f64, dir: [f64; 2], log: f64| ModeTrajectory {
        tau,
        directions: vec![dir; 41],
        log_norms: (0..41).map(|n| log + 0.01 * f64::from(n)).collect(),
    };
    let good = measure_growth(&traj(1.0, [0.6, 0.8], 0.0)).unwrap();
    assert!((good.rate - 0.01).abs() < 1e-12, "{good:?}");
    // A NaN direction panicked inside nalgebra's SVD ("Singular value was NaN").
    for t in [
        traj(1.0, [f64::NAN, 0.0], 0.0),
        traj(1.0, [0.0, f64::INFINITY], 0.0),
    ] {
        let e = measure_growth(&t).unwrap_err();
        assert!(matches!(e, ModelError::NonFinite { .. }), "{e:?}");
    }
    let mut t = traj(1.0, [0.6, 0.8], 0.0);
    t.log_norms[20] = f64::NAN;
    assert!(matches!(
        measure_growth(&t),
        Err(ModelError::NonFinite { .. })
    ));
    // tau = -1 gave the rate with its sign flipped.
    for tau in [-1.0, 0.0, f64::NAN, f64::INFINITY] {
        let e = measure_growth(&traj(tau, [0.6, 0.8], 0.0)).unwrap_err();
        assert!(
            matches!(e, ModelError::InvalidParameter { name: "tau", .. }),
            "{tau}: {e:?}"
        );
    }
    let mut t = traj(1.0, [0.6, 0.8], 0.0);
    t.directions.pop();
    assert!(matches!(
        measure_growth(&t),
        Err(ModelError::DimensionMismatch { .. })
    ));
}

/// A trajectory of `steps` steps of `τ` whose norm grows at `rate` and whose direction is at
/// `angle(n)` after step `n`.
fn rotating(
    tau: f64,
    steps: usize,
    rate: f64,
    angle: impl Fn(usize) -> f64,
) -> motile_models::turing::discrete::ModeTrajectory {
    motile_models::turing::discrete::ModeTrajectory {
        tau,
        directions: (0..=steps)
            .map(|n| [angle(n).cos(), angle(n).sin()])
            .collect(),
        log_norms: (0..=steps).map(|n| rate * tau * n as f64).collect(),
    }
}

/// A rotating, growing amplitude `cⁿ = ρⁿ (cos nθ, sin nθ)` is `c^{n+1} = ρ R(θ) cⁿ` exactly:
/// the matrix fit returns `ln ρ/τ` and `θ/τ`, settled, and the rank indicator is `σ₂/σ₁` of the
/// last window's unit directions (from their 2×2 Gram matrix).
#[test]
fn measure_growth_fits_a_rotating_amplitude() {
    let (rate, theta, tau, steps) = (0.04, 0.3, 0.5, 400usize);
    let angle = |n: usize| n as f64 * theta;
    let t = rotating(tau, steps, rate, angle);
    let m = measure_growth(&t).unwrap();
    assert_eq!(m.fit, FitKind::Matrix);
    assert_eq!(m.steps, steps);
    assert!((m.rate - rate).abs() < 1e-12, "{m:?}");
    assert!((m.frequency - theta / tau).abs() < 1e-12, "{m:?}");
    assert!(m.settled && m.spread < 1e-12, "{m:?}");
    let (mut a, mut b, mut c) = (0.0, 0.0, 0.0);
    for n in 3 * steps / 4..steps {
        let (x, y) = (angle(n).cos(), angle(n).sin());
        (a, b, c) = (a + x * x, b + x * y, c + y * y);
    }
    let (mean, half) = ((a + c) / 2.0, (((a - c) / 2.0).powi(2) + b * b).sqrt());
    let want = ((mean - half) / (mean + half)).sqrt();
    assert!(
        want > 0.5 && (m.rank_ratio - want).abs() < 1e-12,
        "{} vs {want}",
        m.rank_ratio
    );

    // The spread adds the change of frequency to that of the rate, and counts as settled up to
    // 10⁻¹⁰ (1 + |rate|): at rate 100 a frequency that changes by 1.005·10⁻⁸ between the last
    // two quarters is settled (the bound is 1.01·10⁻⁸; 10⁻¹⁰·|rate| would be 10⁻⁸).
    let (rate, df) = (100.0, 1.005e-8);
    let q3 = 3 * steps / 4;
    let angle = |n: usize| {
        let turned = n.min(q3) as f64 * theta;
        turned + n.saturating_sub(q3) as f64 * (theta + df * tau)
    };
    let t = rotating(tau, steps, rate, angle);
    let m = measure_growth(&t).unwrap();
    assert!((m.rate - rate).abs() < 1e-10, "{m:?}");
    assert!((m.frequency - (theta / tau + df)).abs() < 1e-12, "{m:?}");
    assert!((m.spread - df).abs() < 2e-12, "{m:?}");
    assert!(m.settled, "{m:?}");
}

#[test]
fn neumann_eigenpairs_refuses_non_symmetric_matrices() {
    use motile_models::ModelError;
    let (m, a) = q1_mass_stiffness(&unit_square(4));
    // The position of an off-diagonal entry of column 0.
    let off = {
        let sym = a.symbolic();
        sym.col_range(0).find(|&p| sym.row_idx()[p] != 0).unwrap()
    };
    let perturbed = |mat: &motile_fem::SparseMatrix, by: f64| {
        let mut b = mat.clone();
        b.val_mut()[off] *= 1.0 + by;
        b
    };
    // Rounding-level asymmetry passes.
    assert!(neumann_eigenpairs(&perturbed(&m, 1e-15), &perturbed(&a, 1e-15), 3).is_ok());
    // An order-one one was symmetrised away and the pencil's eigenvalues returned. The error's
    // value is a_ij − a_ji of the pair found first, here (row, 0): 1.5 a − a.
    let e = neumann_eigenpairs(&m, &perturbed(&a, 0.5), 3).unwrap_err();
    let orig = a.val()[off];
    assert!(
        matches!(
            e,
            ModelError::InvalidParameter {
                name: "stiffness matrix",
                value,
                ..
            } if (value - 0.5 * orig).abs() <= 1e-14 * orig.abs()
        ),
        "{e:?}, a = {orig}"
    );
    let e = neumann_eigenpairs(&perturbed(&m, 0.5), &a, 3).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::InvalidParameter {
                name: "mass matrix",
                ..
            }
        ),
        "{e:?}"
    );
    let mut nan = a.clone();
    nan.val_mut()[off] = f64::NAN;
    assert!(matches!(
        neumann_eigenpairs(&m, &nan, 3),
        Err(ModelError::NonFinite { .. })
    ));
}

/// All `n` eigenpairs can be asked for (one more is `TooManyModes`): ascending from the constant
/// (`k_h² = 0`), `M`-orthonormal, `A x = k_h² M x`, each scaled so that its first entry of
/// largest magnitude is positive.
#[test]
fn all_eigenpairs_are_normalised() {
    use motile_models::ModelError;
    let (m, a) = q1_mass_stiffness(&unit_square(4));
    let n = m.nrows();
    let e = neumann_eigenpairs(&m, &a, n + 1).unwrap_err();
    assert!(
        matches!(e, ModelError::TooManyModes { requested, available } if requested == n + 1 && available == n),
        "{e:?}"
    );
    let modes = neumann_eigenpairs(&m, &a, n).unwrap();
    assert_eq!(modes.len(), n);
    assert!(modes[0].k2.abs() < 1e-12, "{}", modes[0].k2);
    assert!(modes.windows(2).all(|w| w[0].k2 <= w[1].k2));
    let mul = |mat: &motile_fem::SparseMatrix, x: &[f64]| mat.mul_vec(x).unwrap();
    let dot = |x: &[f64], y: &[f64]| x.iter().zip(y).map(|(a, b)| a * b).sum::<f64>();
    for (i, mi) in modes.iter().enumerate() {
        let mx = mul(&m, &mi.vector);
        let ax = mul(&a, &mi.vector);
        let residual = ax
            .iter()
            .zip(&mx)
            .map(|(a, b)| (a - mi.k2 * b).abs())
            .fold(0.0, f64::max);
        assert!(residual < 1e-11 * (1.0 + mi.k2), "mode {i}: {residual}");
        for (j, mj) in modes.iter().enumerate() {
            let want = if i == j { 1.0 } else { 0.0 };
            let got = dot(&mj.vector, &mx);
            assert!((got - want).abs() < 1e-12, "({i}, {j}): {got}");
        }
        let big = mi
            .vector
            .iter()
            .fold(0.0_f64, |b, v| if v.abs() > b.abs() { *v } else { b });
        assert!(big > 0.0, "mode {i}: largest entry {big}");
    }
}

/// A mode run's parameters: τ > 0 finite, 40 ≤ steps ≤ 10⁷, ε > 0 finite, each refused by
/// name; the boundaries are accepted.
#[test]
fn run_parameters_are_checked_by_name() {
    use motile_models::ModelError;
    use motile_models::turing::discrete::{MAX_STEPS, RunParams};
    let ok = RunParams::default();
    assert!(ok.validate().is_ok());
    let edges = [
        RunParams { steps: 40, ..ok },
        RunParams {
            steps: MAX_STEPS,
            ..ok
        },
        RunParams {
            tau: 1e-300,
            amplitude: 1e-300,
            ..ok
        },
    ];
    for p in edges {
        assert!(p.validate().is_ok(), "{p:?}");
    }
    let bad = [
        ("tau", RunParams { tau: 0.0, ..ok }),
        ("tau", RunParams { tau: -1.0, ..ok }),
        (
            "tau",
            RunParams {
                tau: f64::NAN,
                ..ok
            },
        ),
        (
            "tau",
            RunParams {
                tau: f64::INFINITY,
                ..ok
            },
        ),
        ("steps", RunParams { steps: 39, ..ok }),
        (
            "steps",
            RunParams {
                steps: MAX_STEPS + 1,
                ..ok
            },
        ),
        (
            "amplitude",
            RunParams {
                amplitude: 0.0,
                ..ok
            },
        ),
        (
            "amplitude",
            RunParams {
                amplitude: -1.0,
                ..ok
            },
        ),
        (
            "amplitude",
            RunParams {
                amplitude: f64::NAN,
                ..ok
            },
        ),
        (
            "amplitude",
            RunParams {
                amplitude: f64::INFINITY,
                ..ok
            },
        ),
    ];
    for (name, p) in bad {
        let e = p.validate();
        assert!(
            matches!(e, Err(ModelError::InvalidParameter { name: n, .. }) if n == name),
            "{p:?}: {e:?}"
        );
    }
}

/// A run whose amplitude leaves `[10⁻¹⁵⁰, 10¹⁵⁰]` is rescaled (the scale kept in `ln|cⁿ|`):
/// the fastest-decaying mode of the 4 × 4 square falls by about e^{−800} in 2000 steps (past
/// 10⁻¹⁵⁰ twice, and below the smallest double) and
/// is still measured at its exact 2-SBDF rate. It starts at `ε e` with `e` the unit dominant
/// direction, so `ln|c⁰| = ln ε`.
#[test]
fn long_runs_rescale_without_changing_the_rate() {
    let an = schnakenberg(29.0);
    let (m, a) = q1_mass_stiffness(&unit_square(4));
    let modes = neumann_eigenpairs(&m, &a, m.nrows()).unwrap();
    let tau = 1e-3;
    let scheme = LinearisedSbdf2::new(&an, &m, &a, tau).unwrap();
    assert_eq!(scheme.tau(), tau);
    let mode = modes.last().unwrap();
    let (steps, eps) = (2000, 1e-6);
    let traj = scheme.run(mode, steps, eps).unwrap();
    assert!(
        (traj.log_norms[0] - eps.ln()).abs() < 1e-12,
        "{}",
        traj.log_norms[0]
    );
    // e: the eigenvector of J − k_h² D for the dominant (here real) root.
    let (mat, l) = (an.mode_matrix(mode.k2), an.dispersion(mode.k2)[0]);
    let d = traj.directions[0];
    assert_eq!(l.im, 0.0);
    for i in 0..2 {
        let r = mat[i][0] * d[0] + mat[i][1] * d[1] - l.re * d[i];
        assert!(
            r.abs() < 1e-9 * l.re.abs(),
            "row {i}: {r} ({d:?}, λ = {})",
            l.re
        );
    }
    let last = traj.log_norms[steps];
    assert!(last < -700.0, "ln|c^N| = {last}");
    let measured = measure_growth(&traj).unwrap();
    let want = an.sbdf2_growth_rate(mode.k2, tau).unwrap();
    assert!(
        measured.settled && (measured.rate - want).abs() <= roundoff_tol(want),
        "{measured:?} vs {want}"
    );
}

#[test]
fn mode_runs_refuse_non_finite_modes() {
    use motile_models::ModelError;
    let an = schnakenberg(29.0);
    let (m, a) = q1_mass_stiffness(&unit_square(4));
    let n = m.nrows();
    let scheme = LinearisedSbdf2::new(&an, &m, &a, 1e-3).unwrap();
    // k2 = NaN ran and reported a settled rate.
    let e = scheme
        .measure(
            &DiscreteMode {
                k2: f64::NAN,
                vector: vec![0.5; n],
            },
            40,
            1e-6,
        )
        .unwrap_err();
    assert!(
        matches!(e, ModelError::InvalidParameter { name: "k2", .. }),
        "{e:?}"
    );
    let mut vector = vec![0.5; n];
    vector[3] = f64::NAN;
    let e = scheme
        .measure(&DiscreteMode { k2: 1.0, vector }, 40, 1e-6)
        .unwrap_err();
    assert!(matches!(e, ModelError::NonFinite { .. }), "{e:?}");
    let e = scheme
        .measure(
            &DiscreteMode {
                k2: 1.0,
                vector: vec![0.5; 4],
            },
            40,
            1e-6,
        )
        .unwrap_err();
    assert!(matches!(e, ModelError::DimensionMismatch { .. }), "{e:?}");
    // A zero vector has no direction: xᵀMx = 0 is refused before the run.
    let zero = DiscreteMode {
        k2: 1.0,
        vector: vec![0.0; n],
    };
    let e = scheme.run(&zero, 40, 1e-6).unwrap_err();
    assert!(
        matches!(
            e,
            ModelError::NonFinite {
                what: "mode norm xᵀMx",
                step: None,
            }
        ),
        "{e:?}"
    );
}
