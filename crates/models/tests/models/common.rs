//! Shared helpers: meshes, and an independent Q1 assembly to cross-check `motile-fem`'s.

use faer::sparse::Triplet;
use motile_fem::SparseMatrix;
use motile_mesh::{Point2, QuadMesh};

/// Consistent Q1 mass and stiffness matrices with 2×2 Gauss quadrature (isoparametric map),
/// assembled directly here, independently of `motile-fem`.
pub fn local_q1_mass_stiffness(
    mesh: &QuadMesh,
) -> (motile_fem::SparseMatrix, motile_fem::SparseMatrix) {
    let g = [0.5 - 0.5 / 3f64.sqrt(), 0.5 + 0.5 / 3f64.sqrt()];
    let n = mesh.num_vertices();
    let (mut mt, mut at) = (Vec::new(), Vec::new());
    for cell in mesh.cells() {
        let p: [Point2<f64>; 4] = cell.map(|v| mesh.vertices()[v]);
        let mut me = [[0.0; 4]; 4];
        let mut ae = [[0.0; 4]; 4];
        for &s in &g {
            for &t in &g {
                let phi = [(1.0 - s) * (1.0 - t), s * (1.0 - t), s * t, (1.0 - s) * t];
                let ds = [-(1.0 - t), 1.0 - t, t, -t];
                let dt = [-(1.0 - s), -s, s, 1.0 - s];
                let (mut j00, mut j01, mut j10, mut j11) = (0.0, 0.0, 0.0, 0.0);
                for k in 0..4 {
                    j00 += p[k].x * ds[k];
                    j01 += p[k].x * dt[k];
                    j10 += p[k].y * ds[k];
                    j11 += p[k].y * dt[k];
                }
                let det = j00 * j11 - j01 * j10;
                assert!(det > 0.0);
                let w = 0.25 * det;
                // Physical gradient: J^{-T} (ds, dt).
                let grad: [[f64; 2]; 4] = std::array::from_fn(|k| {
                    [
                        (j11 * ds[k] - j10 * dt[k]) / det,
                        (-j01 * ds[k] + j00 * dt[k]) / det,
                    ]
                });
                for i in 0..4 {
                    for j in 0..4 {
                        me[i][j] += w * phi[i] * phi[j];
                        ae[i][j] += w * (grad[i][0] * grad[j][0] + grad[i][1] * grad[j][1]);
                    }
                }
            }
        }
        for i in 0..4 {
            for j in 0..4 {
                mt.push(Triplet::new(cell[i], cell[j], me[i][j]));
                at.push(Triplet::new(cell[i], cell[j], ae[i][j]));
            }
        }
    }
    (
        SparseMatrix::try_new_from_triplets(n, n, &mt).unwrap(),
        SparseMatrix::try_new_from_triplets(n, n, &at).unwrap(),
    )
}

/// The unit square `[0,1]²` with `nx × nx` cells.
pub fn unit_square(nx: usize) -> QuadMesh {
    motile_mesh::rectangle([0.0, 0.0], [1.0, 1.0], nx, nx).unwrap()
}

/// The unit disk with `refine` global refinements.
pub fn unit_disk(refine: u32) -> QuadMesh {
    motile_mesh::disk(Point2::origin(), 1.0, refine).unwrap()
}

/// `motile-fem`'s mass and stiffness matrices (what the models use).
pub fn q1_mass_stiffness(mesh: &QuadMesh) -> (motile_fem::SparseMatrix, motile_fem::SparseMatrix) {
    motile_models::turing::discrete::mass_and_stiffness(mesh).unwrap()
}
