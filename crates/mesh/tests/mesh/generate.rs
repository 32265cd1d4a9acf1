use approx::assert_relative_eq;
use motile_mesh::{Circle, Point2, Polygonal, disk, rectangle};

/// Thesis Table 3.4: mesh diameter h and boundary-normal error for refinements 0..5.
const TABLE_3_4: [(&str, &str); 6] = [
    ("1.08239", "0.517638"),
    ("0.709704", "0.234199"),
    ("0.404102", "0.114279"),
    ("0.211681", "0.056795"),
    ("0.109097", "0.028355"),
    ("0.055126", "0.014172"),
];

/// Whether `x` rounds to `printed` at the number of decimals printed.
fn rounds_to(x: f64, printed: &str) -> bool {
    let decimals = printed.split('.').nth(1).map_or(0, str::len) as i32;
    let p: f64 = printed.parse().unwrap();
    (x - p).abs() <= 0.5 * 10f64.powi(-decimals)
}

#[test]
fn disk_reproduces_table_3_4() {
    for (r, &(h, n)) in TABLE_3_4.iter().enumerate() {
        let mesh = disk(Point2::origin(), 1.0, r as u32).unwrap();
        assert_eq!(mesh.num_cells(), 5 * 4usize.pow(r as u32));
        assert_eq!(mesh.num_boundary_edges(), 4 * 2usize.pow(r as u32));
        assert!(
            rounds_to(mesh.h_max(), h),
            "h at r = {r}: {} vs {h}",
            mesh.h_max()
        );
        let err = mesh.boundary_normal_rms_error(&Circle::unit()).unwrap();
        assert!(rounds_to(err, n), "normal error at r = {r}: {err} vs {n}");
    }
}

#[test]
fn thesis_mesh_counts() {
    let mesh = disk(Point2::origin(), 1.0, 5).unwrap();
    assert_eq!(mesh.num_cells(), 5120);
    assert_eq!(mesh.num_vertices(), 5185);
    assert_eq!(mesh.num_boundary_edges(), 128);
}

#[test]
fn rectangle_area_kept_by_refinement() {
    let mut mesh = rectangle([-1.0, 0.5], [2.0, 1.75], 3, 2).unwrap();
    for _ in 0..4 {
        mesh = mesh.refined(&Polygonal).unwrap();
        assert_relative_eq!(mesh.area(), 3.0 * 1.25, epsilon = 1e-13);
    }
}
