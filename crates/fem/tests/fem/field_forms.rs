//! The forms of a nodal field check its length: a field shorter than the mesh's node count used
//! to panic during assembly (index out of bounds) and a longer one was silently read from its
//! first entries.

use motile_fem::{Assembler, FemError, QPoint, forms};
use motile_mesh::{Point2, QuadMesh, Vector2, disk, rectangle};

use crate::common::{bits, distorted_square, matvec, nodal};

fn mismatch<T>(r: Result<T, FemError>) -> Option<(&'static str, usize, usize)> {
    match r {
        Err(FemError::LengthMismatch {
            what,
            found,
            expected,
        }) => Some((what, found, expected)),
        _ => None,
    }
}

#[test]
fn a_field_of_the_wrong_length_is_a_length_mismatch_for_every_form() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 3, 3).unwrap();
    let n = mesh.num_vertices();
    assert_eq!(n, 16);
    for len in [0, n - 1, n + 1, 2 * n] {
        let f = vec![1.0; len];
        let w = vec![Vector2::new(1.0, 0.0); len];
        let expect = Some(("field", len, 16));
        assert_eq!(
            mismatch(forms::weighted_laplace_field(&mesh, &f, |r| r)),
            expect
        );
        assert_eq!(mismatch(forms::load_field(&mesh, &f)), expect);
        assert_eq!(mismatch(forms::divergence_load(&mesh, &f)), expect);
        assert_eq!(
            mismatch(forms::advection(&mesh, &w)),
            Some(("velocity field", len, 16))
        );
    }
    // The message carries the numbers.
    let e = forms::load_field(&mesh, &[1.0; 32])
        .err()
        .map(|e| e.to_string());
    assert_eq!(e.as_deref(), Some("field has length 32, expected 16"));
    // A vector field's dofs (2 per node) are not a nodal field of divergence_load.
    assert_eq!(
        mismatch(forms::divergence_load(&mesh, &vec![0.0; 2 * n])),
        Some(("field", 32, 16))
    );
}

/// With the right length the forms assemble exactly what they did before the check: the same
/// kernels written out (bit for bit), and the independent identities of the older tests.
#[test]
fn a_field_of_the_right_length_assembles_as_before() {
    let mesh = distorted_square(5);
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let rho = nodal(&mesh, |p| 1.0 + p.x * p.y);
    let d = |r: f64| 1.0 / (1.0 + 2.0 * r);
    let s = asm
        .bilinear(
            &mesh,
            forms::weighted_laplace_field(&mesh, &rho, d).unwrap(),
        )
        .unwrap();
    let s0 = asm
        .bilinear(&mesh, |q, u, v| d(q.value_of(&rho)) * u.grad.dot(&v.grad))
        .unwrap();
    assert_eq!(bits(s.val()), bits(s0.val()));
    // Constant ρ = 0.5: D = 1/2, S = K/2 (as in `weighted_and_advection_forms`).
    let half = vec![0.5; mesh.num_vertices()];
    let s = asm
        .bilinear(
            &mesh,
            forms::weighted_laplace_field(&mesh, &half, d).unwrap(),
        )
        .unwrap();
    let k = asm.bilinear(&mesh, forms::laplace()).unwrap();
    for (a, b) in s.val().iter().zip(k.val()) {
        assert!((a - 0.5 * b).abs() <= 1e-15, "{a} {b}");
    }
    let w: Vec<Vector2<f64>> = mesh
        .vertices()
        .iter()
        .map(|p| Vector2::new(-p.y, p.x + 0.3))
        .collect();
    let a = asm
        .bilinear(&mesh, forms::advection(&mesh, &w).unwrap())
        .unwrap();
    let a0 = asm
        .bilinear(&mesh, |q, u, v| q.point_value_of(&w).dot(&u.grad) * v.value)
        .unwrap();
    assert_eq!(bits(a.val()), bits(a0.val()));
    let b = asm
        .linear(&mesh, forms::load_field(&mesh, &rho).unwrap())
        .unwrap();
    let b0 = asm
        .linear(&mesh, |q, v| q.value_of(&rho) * v.value)
        .unwrap();
    assert_eq!(bits(&b), bits(&b0));
    // ∫ ρ_h φ_i summed over i is ∫ ρ_h = 1ᵀ M ρ.
    let m = asm.bilinear(&mesh, forms::mass()).unwrap();
    let m_rho: f64 = matvec(&m, &rho).iter().sum();
    assert!((b.iter().sum::<f64>() - m_rho).abs() < 1e-14);
    let mut vasm = Assembler::vector(&mesh).unwrap();
    let mut c = vasm.zero_vector();
    vasm.linear_vector_into(&mesh, &mut c, forms::divergence_load(&mesh, &rho).unwrap())
        .unwrap();
    let mut c0 = vasm.zero_vector();
    vasm.linear_vector_into(&mesh, &mut c0, |q, v| q.value_of(&rho) * v.div())
        .unwrap();
    assert_eq!(bits(&c), bits(&c0));
}

/// A form checked against one mesh and assembled on a mesh with another number of nodes
/// neither panics nor reads the wrong entries: its kernel is NaN and the assembly is
/// `FemError::NonFinite` (naming cell 0).
#[test]
fn a_form_used_on_another_mesh_is_an_error_not_a_panic() {
    let small = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let big = disk(Point2::origin(), 1.0, 2).unwrap();
    let check = |checked: &QuadMesh, used: &QuadMesh| {
        let f = vec![1.0; checked.num_vertices()];
        let w = vec![Vector2::new(1.0, 0.0); checked.num_vertices()];
        let mut asm = Assembler::scalar(used).unwrap();
        let mut vasm = Assembler::vector(used).unwrap();
        let is_nan_at_0 = |r: Result<(), FemError>| matches!(r, Err(FemError::NonFinite { cell: 0, value, .. }) if value.is_nan());
        let form = forms::weighted_laplace_field(checked, &f, |r| r).unwrap();
        assert!(is_nan_at_0(asm.bilinear(used, form).map(|_| ())));
        let form = forms::advection(checked, &w).unwrap();
        assert!(is_nan_at_0(asm.bilinear(used, form).map(|_| ())));
        let form = forms::load_field(checked, &f).unwrap();
        assert!(is_nan_at_0(asm.linear(used, form).map(|_| ())));
        let form = forms::divergence_load(checked, &f).unwrap();
        let mut b = vasm.zero_vector();
        assert!(is_nan_at_0(vasm.linear_vector_into(used, &mut b, form)));
    };
    // Field shorter than the mesh assembled (used to panic) and longer (used to be silent).
    check(&small, &big);
    check(&big, &small);
}

/// A user kernel reading a nodal field of the wrong length through the point's accessors
/// (`value_of`, `grad_of`, `vector_value_of`, `vector_grad_of`, `point_value_of`) gets NaN, so
/// the assembly is `FemError::NonFinite` naming cell 0: never a panic (an empty or short
/// field used to index out of bounds) nor values read from the wrong entries (a longer field
/// used to be read from its first entries). The right length assembles the field's values.
#[test]
fn kernel_accessors_give_nan_for_a_field_of_the_wrong_length() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 3, 3).unwrap();
    let n = mesh.num_vertices();
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let nan_at_0 = |r: Result<Vec<f64>, FemError>| matches!(r, Err(FemError::NonFinite { cell: 0, value, .. }) if value.is_nan());
    for len in [0, 1, n - 1, n + 1, 2 * n] {
        let f = vec![1.0; len];
        let w = vec![Vector2::new(1.0, 2.0); len];
        type Kernel<'k> = &'k (dyn Fn(&motile_fem::QPoint<'_>) -> f64 + Sync);
        let cell_kernels: [Kernel<'_>; 3] = [&|q| q.value_of(&f), &|q| q.grad_of(&f).x, &|q| {
            q.point_value_of(&w).y
        }];
        for (k, kernel) in cell_kernels.iter().enumerate() {
            let r = asm.linear(&mesh, |q, v| kernel(q) * v.value);
            assert!(nan_at_0(r), "kernel {k}, field of {len}");
        }
        let mut b = vec![0.0; n];
        let r = asm.boundary_linear_into(&mesh, &mut b, |e, v| e.value_of(&f) * v.value);
        assert!(nan_at_0(r.map(|()| b)), "boundary, field of {len}");
    }
    // Vector fields: two entries per node.
    let mut vasm = Assembler::vector(&mesh).unwrap();
    for len in [0, 1, n, 2 * n - 1, 2 * n + 2] {
        let f = vec![1.0; len];
        let mut b = vec![0.0; 2 * n];
        let r = vasm.linear_vector_into(&mesh, &mut b, |q, v| q.vector_value_of(&f).dot(&v.value));
        assert!(
            nan_at_0(r.map(|()| b.clone())),
            "vector_value_of, field of {len}"
        );
        let r = vasm.linear_vector_into(&mesh, &mut b, |q, v| {
            q.vector_grad_of(&f)[(0, 1)] * v.value.x
        });
        assert!(
            nan_at_0(r.map(|()| b.clone())),
            "vector_grad_of, field of {len}"
        );
    }
    // The right lengths: ∫ f φ_i sums to the area times f, and ∇ of a constant is zero.
    let f = vec![2.5; n];
    let b = asm.linear(&mesh, |q, v| q.value_of(&f) * v.value).unwrap();
    assert!((b.iter().sum::<f64>() - 2.5).abs() < 1e-14);
    let g = asm
        .linear(&mesh, |q, v| q.grad_of(&f).norm() * v.value)
        .unwrap();
    assert!(g.iter().all(|x| x.abs() < 1e-14));
    let w = vec![Vector2::new(1.0, 2.0); n];
    let b = asm
        .linear(&mesh, |q, v| q.point_value_of(&w).y * v.value)
        .unwrap();
    assert!((b.iter().sum::<f64>() - 2.0).abs() < 1e-14);
    let f2: Vec<f64> = (0..2 * n)
        .map(|i| if i % 2 == 0 { 1.0 } else { 3.0 })
        .collect();
    let mut b = vec![0.0; 2 * n];
    vasm.linear_vector_into(&mesh, &mut b, |q, v| q.vector_value_of(&f2).dot(&v.value))
        .unwrap();
    assert!((b.iter().sum::<f64>() - 4.0).abs() < 1e-14);
}

/// `weighted_laplace` multiplies the stiffness kernel by the coefficient at the quadrature
/// point: a constant 3 gives `3K`, a variable coefficient the kernel written out, bit for bit.
#[test]
fn weighted_laplace_scales_the_stiffness_by_the_coefficient() {
    let mesh = distorted_square(4);
    let mut asm = Assembler::scalar(&mesh).unwrap();
    let k = asm.bilinear(&mesh, forms::laplace()).unwrap();
    let s = asm
        .bilinear(&mesh, forms::weighted_laplace(|_| 3.0))
        .unwrap();
    assert!(k.val().iter().any(|&v| v.abs() > 0.1));
    for (a, b) in s.val().iter().zip(k.val()) {
        assert!(
            (a - 3.0 * b).abs() <= 1e-14 * b.abs().max(1.0),
            "{a} against 3·{b}"
        );
    }
    let d = |q: &QPoint<'_>| 1.0 + q.x().x * q.x().y;
    let s = asm.bilinear(&mesh, forms::weighted_laplace(d)).unwrap();
    let s0 = asm
        .bilinear(&mesh, |q, u, v| d(q) * u.grad.dot(&v.grad))
        .unwrap();
    assert_eq!(bits(s.val()), bits(s0.val()));
}
