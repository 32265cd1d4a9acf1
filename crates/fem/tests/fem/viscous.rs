//! The viscous operator of the force balance: null space = rigid motions; friction makes it SPD.

use motile_fem::{Assembler, forms};
use motile_mesh::{Point2, QuadMesh, disk};

use crate::common::{dense, distorted_square, matvec};

/// Rigid motions in the interleaved ordering: x-translation, y-translation, rotation.
fn rigid_motions(mesh: &QuadMesh) -> [Vec<f64>; 3] {
    let n = mesh.num_vertices();
    let mut r = [vec![0.0; 2 * n], vec![0.0; 2 * n], vec![0.0; 2 * n]];
    for (i, p) in mesh.vertices().iter().enumerate() {
        r[0][2 * i] = 1.0;
        r[1][2 * i + 1] = 1.0;
        r[2][2 * i] = -p.y;
        r[2][2 * i + 1] = p.x;
    }
    r
}

fn sorted_eigenvalues(a: &motile_fem::SparseMatrix) -> Vec<f64> {
    let d = dense(a);
    assert!(
        (&d - d.transpose()).amax() < 1e-13,
        "viscous operator must be symmetric"
    );
    let mut ev: Vec<f64> = d.symmetric_eigen().eigenvalues.iter().copied().collect();
    ev.sort_by(f64::total_cmp);
    ev
}

#[test]
fn null_space_is_exactly_the_rigid_motions() {
    for mesh in [
        disk(Point2::new(0.2, 0.1), 1.0, 1).unwrap(),
        distorted_square(3),
    ] {
        let mut asm = Assembler::vector(&mesh).unwrap();
        let mut a = asm.zero_matrix();
        asm.bilinear_vector_into(&mesh, &mut a, forms::viscous_stress(0.0))
            .unwrap();
        for r in rigid_motions(&mesh) {
            let ar = matvec(&a, &r);
            assert!(
                ar.iter().all(|x| x.abs() < 1e-13),
                "rigid motion not in the kernel"
            );
        }
        let ev = sorted_eigenvalues(&a);
        let top = ev[ev.len() - 1];
        let zero = ev.iter().filter(|&&l| l.abs() < 1e-10 * top).count();
        eprintln!(
            "dofs {}: λ₀..λ₃ = {:?}, λmax = {top:.3}",
            ev.len(),
            &ev[..4]
        );
        assert_eq!(zero, 3, "eigenvalues {:?}", &ev[..5]);
        assert!(ev[3] > 1e-3 * top, "fourth eigenvalue {} too small", ev[3]);
        assert!(ev[0] > -1e-12 * top, "not positive semidefinite");

        // Friction ζ = 2: symmetric positive definite, and equal to A₀ + ζ M.
        let mut af = asm.zero_matrix();
        asm.bilinear_vector_into(&mesh, &mut af, forms::viscous_stress(2.0))
            .unwrap();
        let evf = sorted_eigenvalues(&af);
        eprintln!("with friction ζ = 2: λmin = {:.4e}", evf[0]);
        assert!(evf[0] > 1e-3, "λmin = {}", evf[0]);
        let mut mv = asm.zero_matrix();
        asm.bilinear_vector_into(&mesh, &mut mv, forms::vector_mass())
            .unwrap();
        for i in 0..af.val().len() {
            let d = af.val()[i] - a.val()[i] - 2.0 * mv.val()[i];
            assert!(d.abs() < 1e-14, "entry {i}: {d}");
        }
        // The vector mass sums to 2·area (two components).
        assert!((mv.val().iter().sum::<f64>() - 2.0 * mesh.area()).abs() < 1e-13);
    }
}

#[test]
fn divergence_load_matches_boundary_flux() {
    // For constant f: ∫ f ∇·ψ = ∮ f ψ·n.
    let mesh = disk(Point2::origin(), 1.0, 2).unwrap();
    let mut asm = Assembler::vector(&mesh).unwrap();
    let f = vec![1.5; mesh.num_vertices()];
    let mut b = asm.zero_vector();
    asm.linear_vector_into(&mesh, &mut b, forms::divergence_load(&mesh, &f).unwrap())
        .unwrap();
    let mut c = asm.zero_vector();
    asm.boundary_linear_vector_into(&mesh, &mut c, |e, v| 1.5 * v.value.dot(&e.normal))
        .unwrap();
    let err = b
        .iter()
        .zip(&c)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(err < 1e-14, "{err}");
    assert!(b.iter().any(|x| x.abs() > 1e-2));
    // A vector field evaluates as interleaved dofs.
    let lumped = {
        let mut l = asm.zero_vector();
        asm.linear_vector_into(&mesh, &mut l, forms::vector_lumped_mass())
            .unwrap();
        l
    };
    assert!((lumped.iter().sum::<f64>() - 2.0 * mesh.area()).abs() < 1e-13);
}
