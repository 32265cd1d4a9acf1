//! A disk moved by a prescribed velocity, written as a ParaView time series.
//!
//! The problem: the unit disk (deal.II `hyper_ball`, refined 4 times) is carried by the smooth
//! velocity field `w(x, t) = (0.3 + 0.2 y, 0.1 sin(πx))` for 20 steps of τ = 0.02 with
//! Lagrangian node motion `x^{n+1} = x^n + τ w(x^n)`. Each step writes the nodal field `speed`,
//! the velocity `w` and the cell areas to a `.vtu`, collected in `moving_disk.pvd`.
//!
//! What the output shows: the mesh drifting right and shearing while every cell keeps a
//! positive Jacobian; the nodes keep their reference coordinates (`x_ref`, written too), the
//! labels of material points. The run ends with a sanity check: the area is conserved to
//! O(τ) per step by this divergence-free field (∇·w = 0), so the final area must equal the
//! initial one to 1e-3, and the quality must stay positive.
//!
//! Usage: `cargo run --release --example moving_disk [-- OUT_DIR]` (default `moving_disk_out`).

use std::path::PathBuf;

use motile::mesh::io::{Field, PvdWriter, VtuFormat, VtuWriter};
use motile::mesh::{MeshError, Point2, QuadMesh, Vector2, disk};

/// The example as a small simulation: set up, step, write output, run.
struct Simulation {
    mesh: QuadMesh,
    tau: f64,
    step: usize,
    velocity: Vec<Vector2<f64>>,
    pvd: PvdWriter,
    writer: VtuWriter,
}

impl Simulation {
    fn setup(out: &std::path::Path) -> Result<Self, Box<dyn std::error::Error>> {
        std::fs::create_dir_all(out)?;
        let mesh = disk(Point2::origin(), 1.0, 4)?;
        let n = mesh.num_vertices();
        Ok(Self {
            mesh,
            tau: 0.02,
            step: 0,
            velocity: vec![Vector2::zeros(); n],
            pvd: PvdWriter::create(out.join("moving_disk.pvd"))?,
            writer: VtuWriter::new(VtuFormat::Binary),
        })
    }

    fn update_velocity(&mut self) {
        for (w, p) in self.velocity.iter_mut().zip(self.mesh.vertices()) {
            *w = Vector2::new(0.3 + 0.2 * p.y, 0.1 * (std::f64::consts::PI * p.x).sin());
        }
    }

    fn step(&mut self) -> Result<(), MeshError> {
        self.update_velocity();
        self.mesh.advance(&self.velocity, self.tau)?;
        self.step += 1;
        Ok(())
    }

    fn write_output(&mut self) -> Result<(), MeshError> {
        self.update_velocity();
        let speed: Vec<f64> = self.velocity.iter().map(|w| w.norm()).collect();
        let x_ref: Vec<Vector2<f64>> = self
            .mesh
            .reference_vertices()
            .iter()
            .map(|p| p.coords)
            .collect();
        let area = self.mesh.cell_areas();
        let fields = [
            Field::point_scalar("speed", &speed),
            Field::point_vector("w", &self.velocity),
            Field::point_vector("x_ref", &x_ref),
            Field::cell_scalar("area", &area),
        ];
        let name = format!("moving_disk_{:04}.vtu", self.step);
        let time = self.step as f64 * self.tau;
        self.pvd
            .write_step(time, &name, &mut self.writer, &self.mesh, &fields)?;
        Ok(())
    }

    fn run(&mut self, steps: usize) -> Result<(), Box<dyn std::error::Error>> {
        let area0 = self.mesh.area();
        self.write_output()?;
        for _ in 0..steps {
            self.step()?;
            self.write_output()?;
        }
        let (area, quality) = (self.mesh.area(), self.mesh.quality());
        println!(
            "{} steps: area {area:.6} (initial {area0:.6}), min Jacobian {:.3e}, centroid {:?}",
            self.step,
            quality.min_jacobian,
            self.mesh.centroid().coords.as_slice()
        );
        if (area - area0).abs() > 1e-3 || quality.min_jacobian <= 0.0 {
            return Err(format!("sanity check failed: area {area} vs {area0}").into());
        }
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args()
        .nth(1)
        .map_or_else(|| PathBuf::from("moving_disk_out"), PathBuf::from);
    let mut sim = Simulation::setup(&out)?;
    sim.run(20)?;
    println!("wrote {}", sim.pvd.path().display());
    Ok(())
}
