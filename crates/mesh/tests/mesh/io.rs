//! Mesh files: `.vtu` and `.pvd` writing, `.vtu` and `.msh` reading (our files and meshio's), and
//! every reader error produced by a crafted bad file.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use motile_mesh::io::{
    Field, FieldData, PhysicalName, PvdEntry, PvdWriter, ReadMesh, VtuFormat, VtuWriter, read_mesh,
    read_msh, read_msh_str, read_pvd, read_vtu, read_vtu_bytes, write_vtu,
};
use motile_mesh::{MeshError, Point2, QuadMesh, Vector2, disk, rectangle};
use proptest::prelude::*;

fn bits(p: &[Point2<f64>]) -> Vec<[u64; 2]> {
    p.iter().map(|p| [p.x.to_bits(), p.y.to_bits()]).collect()
}

fn fbits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Awkward values for exactness: shortest forms, extremes, subnormals, signed zero.
const AWKWARD: [f64; 8] = [
    0.1 + 0.2,
    1e-300,
    -5e-324,
    f64::MAX,
    -0.0,
    std::f64::consts::PI,
    1.0 / 3.0,
    123456789.0,
];

struct Disk {
    mesh: QuadMesh,
    u: Vec<f64>,
    beta: Vec<Vector2<f64>>,
    area: Vec<f64>,
    flux: Vec<Vector2<f64>>,
}

fn refined_disk() -> Disk {
    let mesh = disk(Point2::new(0.25, -1.5), 2.0, 3).unwrap();
    let mut u: Vec<f64> = mesh
        .vertices()
        .iter()
        .map(|p| (p.x * 7.0).sin() + p.y.exp())
        .collect();
    u[..AWKWARD.len()].copy_from_slice(&AWKWARD);
    let beta = mesh
        .vertices()
        .iter()
        .map(|p| Vector2::new(p.y / 3.0, -p.x * 0.1))
        .collect();
    let area = mesh.cell_areas();
    let flux = (0..mesh.num_cells())
        .map(|c| Vector2::new(c as f64 * 0.1, 1.0 / (c + 1) as f64))
        .collect();
    Disk {
        mesh,
        u,
        beta,
        area,
        flux,
    }
}

fn fields(d: &Disk) -> [Field<'_>; 4] {
    [
        Field::point_scalar("u", &d.u),
        Field::point_vector("beta", &d.beta),
        Field::cell_scalar("area", &d.area),
        Field {
            name: "flux <&\"'>",
            data: FieldData::CellVector(&d.flux),
        },
    ]
}

fn check_round_trip(d: &Disk, read: &ReadMesh) {
    assert_eq!(bits(read.mesh.vertices()), bits(d.mesh.vertices()));
    assert_eq!(
        bits(read.mesh.reference_vertices()),
        bits(d.mesh.vertices())
    );
    assert_eq!(read.mesh.cells(), d.mesh.cells());
    assert!(
        read.reoriented.is_empty() && read.warnings.is_empty(),
        "{:?}",
        read.warnings
    );
    assert_eq!(fbits(read.point_scalar("u").unwrap()), fbits(&d.u));
    let beta = read.point_field("beta").unwrap();
    assert_eq!(beta.num_components, 3);
    assert!(beta.values.chunks(3).all(|c| c[2] == 0.0));
    assert_eq!(read.point_vector("beta").unwrap(), d.beta);
    assert_eq!(
        fbits(read.cell_field("area").unwrap().as_scalar().unwrap()),
        fbits(&d.area)
    );
    assert_eq!(
        read.cell_field("flux <&\"'>")
            .unwrap()
            .to_vectors()
            .unwrap(),
        d.flux
    );
    let names: Vec<&str> = read.point_fields.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["u", "beta"]);
}

#[test]
fn vtu_round_trip_is_exact_in_both_formats() {
    let d = refined_disk();
    let dir = tempfile::tempdir().unwrap();
    for format in [VtuFormat::Binary, VtuFormat::Ascii] {
        let path = dir.path().join(format!("disk_{format:?}.vtu"));
        write_vtu(&path, &d.mesh, &fields(&d), format).unwrap();
        check_round_trip(&d, &read_vtu(&path).unwrap());
        check_round_trip(&d, &read_mesh(&path).unwrap());
    }
    // Only the two files: the temporary files were renamed away.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 2);
}

#[test]
fn vtu_layout_is_what_paraview_expects() {
    let d = refined_disk();
    let mut w = VtuWriter::new(VtuFormat::Ascii);
    let text = String::from_utf8(w.render(&d.mesh, &fields(&d)).unwrap().to_vec()).unwrap();
    for needle in [
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#,
        format!(
            r#"<Piece NumberOfPoints="{}" NumberOfCells="320">"#,
            d.mesh.num_vertices()
        )
        .as_str(),
        r#"<DataArray type="Float64" Name="beta" NumberOfComponents="3" format="ascii">"#,
        r#"<DataArray type="Float64" Name="flux &lt;&amp;&quot;&apos;&gt;" NumberOfComponents="3" format="ascii">"#,
        r#"<DataArray type="Int64" Name="offsets" format="ascii">"#,
        r#"<DataArray type="UInt8" Name="types" format="ascii">"#,
    ] {
        assert!(text.contains(needle), "{needle}");
    }
    let u = &text[text.find(r#"Name="u""#).unwrap()..];
    assert!(
        u.contains("\n          0.30000000000000004\n          1e-300\n          -5e-324\n"),
        "{u:.200}"
    );
    // The writer reuses its buffer and gives the same bytes again.
    let again = String::from_utf8(w.render(&d.mesh, &fields(&d)).unwrap().to_vec()).unwrap();
    assert_eq!(again, text);
}

#[test]
fn vtu_of_a_moved_mesh_holds_the_current_coordinates() {
    let mut mesh = disk(Point2::origin(), 1.0, 2).unwrap();
    let w: Vec<Vector2<f64>> = mesh.vertices().iter().map(|p| p.coords * 0.1).collect();
    mesh.advance(&w, 0.5).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("moved.vtu");
    write_vtu(&path, &mesh, &[], VtuFormat::Binary).unwrap();
    let read = read_vtu(&path).unwrap();
    assert_eq!(bits(read.mesh.vertices()), bits(mesh.vertices()));
    assert!(read.point_fields.is_empty() && read.cell_fields.is_empty());
}

#[test]
fn writer_refuses_bad_fields() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let short = vec![0.0; 8];
    let ok = vec![0.0; 9];
    let cells = vec![Vector2::zeros(); 4];
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.vtu");
    let err = write_vtu(
        &path,
        &mesh,
        &[Field::point_scalar("u", &short)],
        VtuFormat::Ascii,
    );
    assert!(
        matches!(&err, Err(MeshError::FieldLength { name, found: 8, expected: 9, entities: "vertices" }) if name == "u"),
        "{err:?}"
    );
    let err = write_vtu(
        &path,
        &mesh,
        &[Field::cell_scalar("c", &ok)],
        VtuFormat::Binary,
    );
    assert!(matches!(
        err,
        Err(MeshError::FieldLength {
            expected: 4,
            entities: "cells",
            ..
        })
    ));
    let err = write_vtu(
        &path,
        &mesh,
        &[Field::point_scalar("u", &ok), Field::point_scalar("u", &ok)],
        VtuFormat::Binary,
    );
    assert!(
        matches!(err, Err(MeshError::InvalidFieldName { .. })),
        "{err:?}"
    );
    let err = write_vtu(
        &path,
        &mesh,
        &[Field::cell_vector("", &cells)],
        VtuFormat::Binary,
    );
    assert!(
        matches!(err, Err(MeshError::InvalidFieldName { .. })),
        "{err:?}"
    );
    // A point field and a cell field may share a name.
    write_vtu(
        &path,
        &mesh,
        &[
            Field::point_scalar("u", &ok),
            Field::cell_vector("u", &cells),
        ],
        VtuFormat::Binary,
    )
    .unwrap();
    // No file is left behind by the refused writes, and a bad directory is an I/O error.
    assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    let err = write_vtu(
        dir.path().join("no/such/dir.vtu"),
        &mesh,
        &[],
        VtuFormat::Binary,
    );
    // It names the file asked for, not the temporary file the write starts with.
    let want = dir.path().join("no/such/dir.vtu");
    match err {
        Err(MeshError::Io { path, source, .. }) => {
            assert_eq!(path, want);
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn a_failed_write_keeps_the_previous_file() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("keep.vtu");
    write_vtu(&path, &mesh, &[], VtuFormat::Ascii).unwrap();
    let before = std::fs::read(&path).unwrap();
    let bad = [0.0; 3];
    assert!(
        write_vtu(
            &path,
            &mesh,
            &[Field::point_scalar("u", &bad)],
            VtuFormat::Ascii
        )
        .is_err()
    );
    assert_eq!(std::fs::read(&path).unwrap(), before);
}

/// An I/O error says what was attempted on the file (it said "cannot access" for all):
/// reading a missing file, creating a file in a missing directory, and renaming the written
/// file over a directory; each names the file asked for and leaves no temporary file. (A
/// failed write, as on a full disk, is tested end to end with a file size limit:
/// `io_errors_say_what_was_attempted` in the CLI's tests.)
#[test]
fn io_errors_say_what_was_attempted() {
    use motile_mesh::IoAction;
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let check = |err: MeshError, action: IoAction, path: &Path, message: &str| {
        assert_eq!(err.to_string(), message);
        match err {
            MeshError::Io {
                action: a, path: p, ..
            } => {
                assert_eq!(a, action);
                assert_eq!(p, path);
            }
            other => panic!("{other:?}"),
        }
    };
    let missing = dir.path().join("missing.vtu");
    check(
        read_vtu(&missing).unwrap_err(),
        IoAction::Read,
        &missing,
        &format!("cannot read {}", missing.display()),
    );
    let msh = dir.path().join("missing.msh");
    check(
        read_msh(&msh).unwrap_err(),
        IoAction::Read,
        &msh,
        &format!("cannot read {}", msh.display()),
    );
    let pvd = dir.path().join("missing.pvd");
    check(
        read_pvd(&pvd).unwrap_err(),
        IoAction::Read,
        &pvd,
        &format!("cannot read {}", pvd.display()),
    );
    let nowhere = dir.path().join("no/such/dir.vtu");
    check(
        write_vtu(&nowhere, &mesh, &[], VtuFormat::Binary).unwrap_err(),
        IoAction::Create,
        &nowhere,
        &format!("cannot create {}", nowhere.display()),
    );
    let taken = dir.path().join("taken.vtu");
    std::fs::create_dir(&taken).unwrap();
    std::fs::write(taken.join("inside"), "x").unwrap();
    check(
        write_vtu(&taken, &mesh, &[], VtuFormat::Binary).unwrap_err(),
        IoAction::Rename,
        &taken,
        &format!("cannot rename the written file to {}", taken.display()),
    );
    let pvd = dir.path().join("taken.pvd");
    std::fs::create_dir(&pvd).unwrap();
    std::fs::write(pvd.join("inside"), "x").unwrap();
    check(
        PvdWriter::create(&pvd).err().unwrap(),
        IoAction::Rename,
        &pvd,
        &format!("cannot rename the written file to {}", pvd.display()),
    );
    // Only what the test made is left: no temporary file.
    let mut names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["taken.pvd", "taken.vtu"]);
}

#[test]
fn pvd_collection_is_rewritten_after_each_step() {
    let dir = tempfile::tempdir().unwrap();
    let pvd_path = dir.path().join("run.pvd");
    let mesh = rectangle([0.0, 0.0], [2.0, 1.0], 4, 2).unwrap();
    let mut vtu = VtuWriter::new(VtuFormat::Binary);
    let mut pvd = PvdWriter::create(&pvd_path).unwrap();
    assert_eq!(read_pvd(&pvd_path).unwrap(), []);
    let mut u = vec![0.0; mesh.num_vertices()];
    for step in 0..4 {
        u.iter_mut().for_each(|x| *x += 0.5);
        let t = 0.1 * f64::from(step);
        let file = format!("out/u_{step:04}.vtu");
        if step == 0 {
            std::fs::create_dir(dir.path().join("out")).unwrap();
        }
        let written = pvd
            .write_step(t, &file, &mut vtu, &mesh, &[Field::point_scalar("u", &u)])
            .unwrap();
        assert_eq!(written, dir.path().join(&file));
        // After every step the collection on disk is complete.
        let entries = read_pvd(&pvd_path).unwrap();
        assert_eq!(entries.len(), step as usize + 1);
        assert_eq!(
            entries.last().unwrap(),
            &PvdEntry {
                time: t,
                file: file.clone()
            }
        );
    }
    let text = std::fs::read_to_string(&pvd_path).unwrap();
    let expected = concat!(
        "<?xml version=\"1.0\"?>\n",
        "<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n",
        "  <Collection>\n",
        "    <DataSet timestep=\"0.0\" group=\"\" part=\"0\" file=\"out/u_0000.vtu\"/>\n",
        "    <DataSet timestep=\"0.1\" group=\"\" part=\"0\" file=\"out/u_0001.vtu\"/>\n",
        "    <DataSet timestep=\"0.2\" group=\"\" part=\"0\" file=\"out/u_0002.vtu\"/>\n",
        "    <DataSet timestep=\"0.30000000000000004\" group=\"\" part=\"0\" file=\"out/u_0003.vtu\"/>\n",
        "  </Collection>\n",
        "</VTKFile>\n"
    );
    assert_eq!(text, expected);
    // Each referenced file reads back with its step's data.
    for (k, e) in read_pvd(&pvd_path).unwrap().iter().enumerate() {
        let read = read_vtu(dir.path().join(&e.file)).unwrap();
        assert!(
            read.point_scalar("u")
                .unwrap()
                .iter()
                .all(|&x| x == 0.5 * (k + 1) as f64)
        );
    }
    // An absolute path inside the directory is stored relative; a non-finite time is refused.
    pvd.add(0.5, dir.path().join("extra.vtu")).unwrap();
    assert_eq!(pvd.entries().last().unwrap().file, "extra.vtu");
    assert!(matches!(
        pvd.add(f64::NAN, "x.vtu"),
        Err(MeshError::InvalidParameter { .. })
    ));
    assert_eq!(read_pvd(&pvd_path).unwrap().len(), 5);
    // Resuming from a checkpoint at t = 0.2 keeps the entries up to it.
    let resumed = PvdWriter::resume(&pvd_path, 0.2).unwrap();
    assert_eq!(resumed.entries().len(), 3);
    assert_eq!(read_pvd(&pvd_path).unwrap().len(), 3);
    // A NaN bound is an error and leaves the file alone (it used to rewrite it empty).
    assert!(matches!(
        PvdWriter::resume(&pvd_path, f64::NAN),
        Err(MeshError::InvalidParameter { .. })
    ));
    assert_eq!(read_pvd(&pvd_path).unwrap().len(), 3);
    // Only the collection, the extra directory and no temporary files.
    let names: Vec<String> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .collect();
    assert_eq!(names.len(), 2, "{names:?}");
}

/// Field names with a tab, a newline or a carriage return round-trip: written as character
/// references (a literal one in an attribute reads back as a space: XML attribute-value
/// normalisation), as are markup characters and non-ASCII text. A name XML cannot hold at all
/// (another control character) is refused.
#[test]
fn vtu_field_names_round_trip_exactly() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 2, 2).unwrap();
    let names = [
        "tab\there",
        "line\nfeed",
        "carriage\rreturn",
        "crlf\r\nend",
        "  spaces around  ",
        "<&\"'>",
        "&#9; &amp; literally",
        "ünïcødé λ 場",
        "all\t<&>\n\"'\r",
    ];
    let values: Vec<Vec<f64>> = (0..names.len())
        .map(|k| vec![k as f64; mesh.num_vertices()])
        .collect();
    let fields: Vec<Field<'_>> = names
        .iter()
        .zip(&values)
        .map(|(n, v)| Field::point_scalar(n, v))
        .collect();
    for format in [VtuFormat::Ascii, VtuFormat::Binary] {
        let mut w = VtuWriter::new(format);
        let bytes = w.render(&mesh, &fields).unwrap().to_vec();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.contains(r#"Name="tab&#9;here""#), "{text}");
        assert!(text.contains(r#"Name="line&#10;feed""#), "{text}");
        assert!(text.contains(r#"Name="crlf&#13;&#10;end""#), "{text}");
        // No literal tab or carriage return anywhere, and no newline inside a tag.
        assert!(!text.contains(['\t', '\r']));
        assert!(
            text.lines()
                .all(|l| !l.contains("<DataArray") || l.ends_with('>'))
        );
        let read = read_vtu_bytes(&bytes, Path::new("names.vtu")).unwrap();
        let got: Vec<&str> = read.point_fields.iter().map(|f| f.name.as_str()).collect();
        assert_eq!(got, names, "{format:?}");
        for (n, v) in names.iter().zip(&values) {
            assert_eq!(read.point_scalar(n), Some(&v[..]), "{n:?}");
        }
    }
    let ok = vec![0.0; mesh.num_vertices()];
    for bad in ["bell\u{7}", "nul\u{0}", "esc\u{1b}[0m", "\u{FFFF}"] {
        let mut w = VtuWriter::new(VtuFormat::Ascii);
        let err = w
            .render(&mesh, &[Field::point_scalar(bad, &ok)])
            .map(|_| ());
        match err {
            Err(MeshError::InvalidFieldName { name, reason }) => {
                assert_eq!(name, bad);
                assert!(reason.contains("XML"), "{reason}");
            }
            other => panic!("{bad:?}: {other:?}"),
        }
    }
}

/// The reader decodes character references in names written by other tools, and a malformed
/// attribute is an error naming it (an unknown entity used to read as a field named "").
#[test]
fn vtu_reader_decodes_and_checks_attributes() {
    let quad: &[i64] = &[0, 1, 4, 3];
    let text = vtu(
        &TWO,
        &[(9, quad)],
        &[("a&#9;b&#x0A;c&#13;&lt;", &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0])],
    );
    let read = read_str(&text).unwrap();
    assert_eq!(read.point_fields[0].name, "a\tb\nc\r<");
    // A literal tab or newline is normalised to a space, as XML prescribes.
    let read = read_str(&vtu(&TWO, &[(9, quad)], &[("a\tb\nc", &[0.0; 6])])).unwrap();
    assert_eq!(read.point_fields[0].name, "a b c");
    for bad in ["a&bogus;b", "a&b", "a&#xZZ;"] {
        let err = read_str(&vtu(&TWO, &[(9, quad)], &[(bad, &[0.0; 6])])).unwrap_err();
        let message = parse_message(&err);
        assert!(
            message.contains("line 6")
                && message.contains("<DataArray>")
                && message.contains("Name"),
            "{bad}: {message}"
        );
    }
}

/// `.pvd` file names with a tab, newline or carriage return, markup characters or non-ASCII
/// text are listed and read back exactly; a name XML cannot hold is refused before anything is
/// written.
#[test]
fn pvd_file_names_round_trip_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let pvd_path = dir.path().join("names.pvd");
    let mut pvd = PvdWriter::create(&pvd_path).unwrap();
    let files = [
        "tab\t.vtu",
        "new\nline.vtu",
        "cr\r.vtu",
        "<&\"'>.vtu",
        "ü λ.vtu",
    ];
    for (k, f) in files.iter().enumerate() {
        pvd.add(k as f64, f).unwrap();
    }
    let text = std::fs::read_to_string(&pvd_path).unwrap();
    assert!(text.contains(r#"file="tab&#9;.vtu""#), "{text}");
    assert!(!text.contains(['\t', '\r']));
    let read: Vec<String> = read_pvd(&pvd_path)
        .unwrap()
        .into_iter()
        .map(|e| e.file)
        .collect();
    assert_eq!(read, files);
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 1, 1).unwrap();
    let mut vtu = VtuWriter::new(VtuFormat::Binary);
    for bad in ["bell\u{7}.vtu", "\u{FFFE}.vtu"] {
        assert!(matches!(
            pvd.add(9.0, bad),
            Err(MeshError::InvalidParameter {
                name: "pvd entry",
                ..
            })
        ));
        assert!(matches!(
            pvd.write_step(9.0, bad, &mut vtu, &mesh, &[]),
            Err(MeshError::InvalidParameter {
                name: "pvd entry",
                ..
            })
        ));
        assert!(!dir.path().join(bad).exists());
        let entries = vec![PvdEntry {
            time: 0.0,
            file: bad.into(),
        }];
        assert!(matches!(
            PvdWriter::with_entries(dir.path().join("other.pvd"), entries),
            Err(MeshError::InvalidParameter { .. })
        ));
    }
    assert_eq!(read_pvd(&pvd_path).unwrap().len(), files.len());
    // A malformed attribute is an error naming it, not a missing file name.
    std::fs::write(
        &pvd_path,
        "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"0\" file=\"a&b.vtu\"/></Collection></VTKFile>",
    )
    .unwrap();
    let err = read_pvd(&pvd_path).unwrap_err();
    assert!(err.to_string().contains("attribute file"), "{err}");
}

/// A `.pvd` named without a directory has its entries in `.`, the working directory (not in
/// the empty path). The test writes one into the working directory and removes it.
#[test]
fn pvd_writer_directory_of_a_bare_file_name() {
    struct Remove(&'static str);
    impl Drop for Remove {
        fn drop(&mut self) {
            let _ = std::fs::remove_file(self.0);
        }
    }
    let name = "motile-mesh-test-bare-name.pvd";
    let _remove = Remove(name);
    let w = PvdWriter::create(name).unwrap();
    assert_eq!(w.directory(), Path::new("."));
    assert_eq!(w.path(), Path::new(name));
    let dir = tempfile::tempdir().unwrap();
    let nested = dir.path().join("c.pvd");
    assert_eq!(PvdWriter::create(&nested).unwrap().directory(), dir.path());
}

/// The `.pvd` reader refuses a data set without a finite time or a file, a truncated file, one
/// without `<Collection>` and malformed XML, each a parse error naming the line: of the element,
/// of the end of a truncated file, of the malformed XML.
#[test]
fn pvd_reader_refuses_bad_files_naming_the_line() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.pvd");
    for (text, expected) in [
        (
            "<VTKFile type=\"Collection\"><Collection><DataSet file=\"a.vtu\"/>",
            "line 1: DataSet without a valid (finite) timestep",
        ),
        (
            "<VTKFile type=\"Collection\"><Collection><DataSet timestep=\"inf\" file=\"a.vtu\"/>",
            "line 1: DataSet without a valid (finite) timestep",
        ),
        (
            "<VTKFile type=\"Collection\"><Collection>",
            "line 1: the file ends early (truncated?)",
        ),
        ("<VTKFile/>", "line 1: no <Collection> element"),
        (
            "<VTKFile type=\"Collection\">\n<Collection>\n\n  <DataSet file=\"a.vtu\"/>\n",
            "line 4: DataSet without a valid (finite) timestep",
        ),
        (
            "<VTKFile type=\"Collection\">\n<Collection>\n<DataSet timestep=\"0\"/>",
            "line 3: DataSet without a file",
        ),
        (
            "<VTKFile type=\"Collection\">\n<Collection>\n\n",
            "line 4: the file ends early (truncated?)",
        ),
        (
            "\n\n<VTKFile type=\"Collection\"/>",
            "line 1: no <Collection> element",
        ),
    ] {
        std::fs::write(&path, text).unwrap();
        assert_eq!(parse_message(&read_pvd(&path).unwrap_err()), expected);
    }
    std::fs::write(&path, "<VTKFile>\n<Collection>\n</Wrong>\n").unwrap();
    let m = parse_message(&read_pvd(&path).unwrap_err());
    assert!(m.starts_with("line 3: malformed XML"), "{m}");
}

// --------------------------------------------------------------------------------------------
// Files written by meshio 5.3.5 (`.txt` so that the repository's `*.vtu` ignore rule keeps them):
// a 3×2 grid of unit quads on [0,3]×[0,2] with cell 4 clockwise, two line cells, an unused
// point (9, 9), point data u, v, velocity and cell data id.

const MESHIO_ASCII: &str = include_str!("data/meshio_ascii.vtu.txt");
const MESHIO_BINARY: &str = include_str!("data/meshio_binary.vtu.txt");
const MESHIO_ZLIB: &str = include_str!("data/meshio_zlib.vtu.txt");

#[test]
fn reads_meshio_files() {
    let u: Vec<f64> = (0..12).map(|k| 0.1 * f64::from(k) + 1.0 / 3.0).collect();
    let v: Vec<f64> = (0..12).map(|k| f64::from(k).sin()).collect();
    for (text, exact) in [
        (MESHIO_ASCII, false),
        (MESHIO_BINARY, true),
        (MESHIO_ZLIB, true),
    ] {
        let read = read_vtu_bytes(text.as_bytes(), Path::new("meshio.vtu")).unwrap();
        let m = &read.mesh;
        assert_eq!(
            (m.num_cells(), m.num_vertices(), m.num_boundary_edges()),
            (6, 12, 10)
        );
        assert!((m.area() - 6.0).abs() < 1e-14);
        assert_eq!(read.reoriented, [4]);
        assert_eq!(read.warnings.len(), 3, "{:?}", read.warnings); // lines, unused point, clockwise
        assert!(
            read.warnings
                .iter()
                .any(|w| w.contains("reoriented") && w.contains("cell 6"))
        );
        let (ru, rv) = (
            read.point_scalar("u").unwrap(),
            read.point_scalar("v").unwrap(),
        );
        for (a, b) in ru.iter().zip(&u).chain(rv.iter().zip(&v)) {
            if exact {
                assert_eq!(a.to_bits(), b.to_bits());
            } else {
                assert!((a - b).abs() <= 1e-11 * b.abs().max(1.0), "{a} {b}");
            }
        }
        let vel = read.point_vector("velocity").unwrap();
        assert!(
            vel.iter()
                .zip(m.vertices())
                .all(|(w, p)| *w == Vector2::new(p.x, -p.y))
        );
        assert_eq!(
            read.cell_field("id").unwrap().values,
            [0.0, 1.0, 2.0, 3.0, 4.0, 5.0]
        );
        assert_eq!(read.require_point_scalar("u").unwrap().len(), 12);
        let err = read.require_point_scalar("rho").unwrap_err();
        assert!(matches!(err, MeshError::MissingField { .. }), "{err}");
        assert!(err.to_string().contains("\"velocity\""), "{err}");
    }
}

// --------------------------------------------------------------------------------------------
// Crafted `.vtu` files.

/// An ASCII `.vtu` with the given points, cells (VTK type, points) and point data.
fn vtu(points: &[[f64; 2]], cells: &[(u8, &[i64])], point_data: &[(&str, &[f64])]) -> String {
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"0.1\">\n<UnstructuredGrid>"
    );
    let _ = writeln!(
        s,
        "<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">",
        points.len(),
        cells.len()
    );
    s.push_str("<PointData>\n");
    for (name, v) in point_data {
        let _ = writeln!(
            s,
            "<DataArray type=\"Float64\" Name=\"{name}\" format=\"ascii\">"
        );
        for x in *v {
            let _ = write!(s, "{x:?} ");
        }
        s.push_str("\n</DataArray>\n");
    }
    s.push_str("</PointData>\n<Points>\n<DataArray type=\"Float32\" NumberOfComponents=\"3\" format=\"ascii\">\n");
    for p in points {
        let _ = writeln!(s, "{} {} 0", p[0], p[1]);
    }
    s.push_str("</DataArray>\n</Points>\n<Cells>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">\n");
    for (_, c) in cells {
        for v in *c {
            let _ = write!(s, "{v} ");
        }
        s.push('\n');
    }
    s.push_str("</DataArray>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"ascii\">\n");
    let mut o = 0;
    for (_, c) in cells {
        o += c.len();
        let _ = write!(s, "{o} ");
    }
    s.push_str("\n</DataArray>\n<DataArray type=\"UInt8\" Name=\"types\" format=\"ascii\">\n");
    for (t, _) in cells {
        let _ = write!(s, "{t} ");
    }
    s.push_str("\n</DataArray>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n</VTKFile>\n");
    s
}

/// Two unit squares side by side: points 0..6 on [0,2]×[0,1].
const TWO: [[f64; 2]; 6] = [
    [0.0, 0.0],
    [1.0, 0.0],
    [2.0, 0.0],
    [0.0, 1.0],
    [1.0, 1.0],
    [2.0, 1.0],
];

fn read_str(text: &str) -> Result<ReadMesh, MeshError> {
    read_vtu_bytes(text.as_bytes(), Path::new("crafted.vtu"))
}

fn parse_message(err: &MeshError) -> String {
    match err {
        MeshError::Parse { message, .. } => message.clone(),
        other => panic!("expected a parse error, got {other:?}"),
    }
}

fn invalid(err: &MeshError) -> (&str, &MeshError) {
    match err {
        MeshError::InvalidMeshFile { place, error, .. } => (place.as_str(), &**error),
        other => panic!("expected an invalid-mesh error, got {other:?}"),
    }
}

#[test]
fn crafted_vtu_valid_with_lines_and_unused_points() {
    let mut pts = TWO.to_vec();
    pts.insert(2, [5.0, 5.0]); // unused point 2; the others shift
    let text = vtu(
        &pts,
        &[
            (3, &[0, 1]),
            (9, &[0, 1, 5, 4]),
            (9, &[1, 3, 6, 5]),
            (1, &[2]),
        ],
        &[("u", &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0])],
    );
    // Field data (as VTK writes for time values) is ignored, whatever its type.
    let text = text.replace(
        "<UnstructuredGrid>\n",
        "<UnstructuredGrid>\n<FieldData>\n<DataArray type=\"Float64\" Name=\"TimeValue\" \
         NumberOfTuples=\"1\" format=\"ascii\">0.5</DataArray>\n<DataArray type=\"String\" \
         Name=\"s\" format=\"ascii\">104 105 0</DataArray>\n</FieldData>\n",
    );
    assert!(text.contains("TimeValue"));
    let read = read_str(&text).unwrap();
    assert_eq!(read.mesh.num_cells(), 2);
    assert_eq!(read.mesh.num_vertices(), 6);
    assert_eq!(
        read.point_scalar("u").unwrap(),
        [0.0, 1.0, 3.0, 4.0, 5.0, 6.0]
    );
    assert_eq!(
        read.warnings,
        [
            "2 vertex or line cell(s) ignored",
            "1 point(s) used by no quadrilateral dropped, with their point data"
        ]
    );
    // A point no cell uses may lie off the plane: it is dropped, not checked.
    let off = text.replace("5 5 0\n", "5 5 3\n");
    assert_ne!(off, text);
    assert_eq!(read_str(&off).unwrap().mesh.num_vertices(), 6);
}

/// Point data may hold NaN or infinity (`point_scalar` reads them), but not where finite
/// values are required: `require_finite_point_scalar` names the field, the value's index in the
/// file and the line of its array; a non-finite value of a dropped point does not count.
#[test]
fn crafted_vtu_non_finite_point_data() {
    let mut pts = TWO.to_vec();
    pts.insert(2, [5.0, 5.0]); // unused point 2: dropped with its value
    let cells: [(u8, &[i64]); 2] = [(9, &[0, 1, 5, 4]), (9, &[1, 3, 6, 5])];
    let good = vtu(
        &pts,
        &cells,
        &[("u", &[0.0, 1.0, f64::NAN, 3.0, 4.0, 5.0, 6.0])],
    );
    let read = read_str(&good).unwrap();
    assert_eq!(
        read.require_finite_point_scalar("u").unwrap(),
        [0.0, 1.0, 3.0, 4.0, 5.0, 6.0]
    );
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let text = vtu(
            &pts,
            &cells,
            &[
                ("v", &[0.0; 7]),
                ("u", &[0.0, 1.0, f64::NAN, 3.0, bad, 5.0, bad]),
            ],
        );
        let read = read_str(&text).unwrap();
        assert!(!read.point_scalar("u").unwrap()[3].is_finite());
        assert!(read.require_finite_point_scalar("v").is_ok());
        let err = read.require_finite_point_scalar("u").unwrap_err();
        assert!(matches!(err, MeshError::NonFiniteField { .. }), "{err}");
        assert_eq!(
            err.to_string(),
            "line 9: DataArray \"u\": value 4 is not finite"
        );
    }
}

/// A vector point field may hold NaN or infinity too, also at a dropped point; the values kept
/// are those of the points kept.
#[test]
fn crafted_vtu_non_finite_vector_point_data() {
    let mut pts = TWO.to_vec();
    pts.insert(2, [5.0, 5.0]); // unused point 2: dropped with its value
    let text = vtu(&pts, &[(9, &[0, 1, 5, 4]), (9, &[1, 3, 6, 5])], &[]);
    let mut w: Vec<f64> = (0..7).flat_map(|p| [p as f64, -(p as f64), 0.0]).collect();
    w[3] = f64::NAN; // point 1, x
    w[6] = f64::INFINITY; // point 2 (dropped), x
    let values: Vec<String> = w.iter().map(|x| format!("{x:?}")).collect();
    let text = text.replacen(
        "<PointData>\n",
        &format!(
            "<PointData>\n<DataArray type=\"Float64\" Name=\"w\" NumberOfComponents=\"3\" \
             format=\"ascii\">{}</DataArray>\n",
            values.join(" ")
        ),
        1,
    );
    let read = read_str(&text).unwrap();
    let v = read.point_vector("w").unwrap();
    assert_eq!(v.len(), 6);
    assert!(v[1].x.is_nan() && v[1].y == -1.0);
    for (k, p) in [(0, 0.0), (2, 3.0), (5, 6.0)] {
        assert_eq!(v[k], Vector2::new(p, -p), "{k}");
    }
}

#[test]
fn crafted_vtu_errors() {
    let good = vtu(
        &TWO,
        &[(9, &[0, 1, 4, 3]), (9, &[1, 2, 5, 4])],
        &[("u", &[0.0; 6])],
    );
    assert!(read_str(&good).is_ok());

    // Truncated: anywhere in the middle.
    for cut in [good.len() / 3, good.len() / 2, good.len() - 12] {
        let err = read_str(&good[..cut]).unwrap_err();
        let m = parse_message(&err);
        assert!(m.starts_with("line "), "{m}");
    }
    let m = parse_message(&read_str(&good[..good.len() / 2]).unwrap_err());
    assert!(m.contains("truncated"), "{m}");

    // Garbage.
    for g in ["", "hello world", "\u{0}\u{1}\u{2}<<<>>>", "<a><b></a>"] {
        let err = read_str(g).unwrap_err();
        assert!(matches!(err, MeshError::Parse { .. }), "{g:?}: {err}");
    }
    let m = parse_message(&read_str(&good.replace("1 1 0", "1 x 0")).unwrap_err());
    assert!(
        m.contains("not a number") && m.starts_with("line 11:"),
        "{m}"
    );

    // Index out of range.
    let text = vtu(&TWO, &[(9, &[0, 1, 4, 3]), (9, &[1, 2, 9, 4])], &[]);
    let err = read_str(&text).unwrap_err();
    let (place, inner) = invalid(&err);
    assert_eq!(place, "cell 1");
    assert!(matches!(
        inner,
        MeshError::VertexOutOfRange {
            cell: 1,
            vertex: 9,
            num_vertices: 6
        }
    ));
    let text = vtu(&TWO, &[(9, &[0, 1, 4, -3])], &[]);
    assert!(matches!(
        invalid(&read_str(&text).unwrap_err()).1,
        MeshError::VertexOutOfRange { .. }
    ));

    // Non-quad cells.
    let text = vtu(&TWO, &[(9, &[0, 1, 4, 3]), (5, &[1, 2, 5])], &[]);
    let m = parse_message(&read_str(&text).unwrap_err());
    assert!(m.contains("cell 1 is a triangle (VTK type 5)"), "{m}");
    let text = vtu(&TWO, &[(28, &[0, 1, 4, 3, 0, 1, 4, 3, 2])], &[]);
    assert!(parse_message(&read_str(&text).unwrap_err()).contains("biquadratic"));

    // Duplicate cells.
    let text = vtu(&TWO, &[(9, &[0, 1, 4, 3]), (9, &[1, 4, 3, 0])], &[]);
    let err = read_str(&text).unwrap_err();
    let (place, inner) = invalid(&err);
    assert_eq!(place, "cell 0 and cell 1");
    assert!(matches!(inner, MeshError::DuplicateCell { .. }), "{inner}");

    // Degenerate cell: three collinear corners.
    let pts = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [0.0, 1.0]];
    let err = read_str(&vtu(&pts, &[(9, &[0, 1, 2, 3])], &[])).unwrap_err();
    let (place, inner) = invalid(&err);
    assert_eq!(place, "cell 0");
    assert!(
        matches!(inner, MeshError::DegenerateCell { cell: 0, .. }),
        "{inner}"
    );
    assert!(
        err.to_string()
            .starts_with("crafted.vtu: cell 0: cell 0 is degenerate"),
        "{err}"
    );

    // Clockwise: reoriented, with a warning naming the cell.
    let text = vtu(&TWO, &[(9, &[0, 1, 4, 3]), (9, &[1, 4, 5, 2])], &[]);
    let read = read_str(&text).unwrap();
    assert_eq!(read.reoriented, [1]);
    assert_eq!(read.mesh.cells()[1], [1, 2, 5, 4]);
    assert!(read.warnings[0].contains("cell 1"), "{:?}", read.warnings);

    // Disconnected: two squares sharing only a corner are refused (non-manifold vertex), two
    // apart are disconnected.
    let mut pts = TWO[..2].to_vec();
    pts.extend([
        [1.0, 1.0],
        [0.0, 1.0],
        [5.0, 5.0],
        [6.0, 5.0],
        [6.0, 6.0],
        [5.0, 6.0],
    ]);
    let err = read_str(&vtu(&pts, &[(9, &[0, 1, 2, 3]), (9, &[4, 5, 6, 7])], &[])).unwrap_err();
    let (place, inner) = invalid(&err);
    assert_eq!(place, "cell 1");
    assert!(
        matches!(
            inner,
            MeshError::Disconnected {
                components: 2,
                cell: 1
            }
        ),
        "{inner}"
    );

    // Wrong counts and unsupported content.
    let m = parse_message(
        &read_str(&good.replace("NumberOfPoints=\"6\"", "NumberOfPoints=\"7\"")).unwrap_err(),
    );
    assert!(m.contains("expected 21 values, found 18"), "{m}");
    let m =
        parse_message(&read_str(&good.replace("UnstructuredGrid\"", "PolyData\"")).unwrap_err());
    assert!(m.contains("PolyData"), "{m}");
    let m = parse_message(&read_str(&good.replace("1 1 0", "1 1 0.5")).unwrap_err());
    assert!(m.contains("planar"), "{m}");
    let no_cells = vtu(&TWO, &[(3, &[0, 1])], &[]);
    let m = parse_message(&read_str(&no_cells).unwrap_err());
    assert!(m.contains("no quadrilateral"), "{m}");
}

#[test]
fn crafted_binary_vtu_errors() {
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 3, 3).unwrap();
    let u = vec![1.5; mesh.num_vertices()];
    let mut w = VtuWriter::new(VtuFormat::Binary);
    let good = String::from_utf8(
        w.render(&mesh, &[Field::point_scalar("u", &u)])
            .unwrap()
            .to_vec(),
    )
    .unwrap();
    assert!(read_str(&good).is_ok());
    // Cut inside the base64 of the points.
    let start = good.find("<Points>").unwrap();
    let data = start + good[start..].find("format=\"binary\">").unwrap() + 30;
    let cut = format!(
        "{}</DataArray>{}",
        &good[..data],
        &good[good[data..].find("</DataArray>").unwrap() + data + 12..]
    );
    let m = parse_message(&read_str(&cut).unwrap_err());
    assert!(m.contains("truncated") || m.contains("base64"), "{m}");
    // Corrupt base64.
    let bad = good.replacen("AAAA", "A*AA", 1);
    let m = parse_message(&read_str(&bad).unwrap_err());
    assert!(m.contains("base64"), "{m}");
    // Truncated at the end of the file.
    let m = parse_message(&read_str(&good[..good.len() - 40]).unwrap_err());
    assert!(m.contains("truncated") || m.contains("XML"), "{m}");
}

/// `text` with its `<DataArray … Name="connectivity" …>…</DataArray>` element replaced by
/// `element`.
fn with_connectivity(text: &str, element: &str) -> String {
    let start = text
        .find("<DataArray type=\"Int32\" Name=\"connectivity\"")
        .unwrap();
    let end = start + text[start..].find("</DataArray>").unwrap() + "</DataArray>".len();
    format!("{}{element}{}", &text[..start], &text[end..])
}

/// The cell arrays may have any VTK integer type (VTK writes Int64, older tools Int32, UInt32
/// or smaller types), in ASCII or binary, little- or big-endian; a floating-point type is
/// refused even when its values are integers.
#[test]
fn crafted_vtu_connectivity_of_every_integer_type() {
    use base64::Engine as _;
    let b64 = base64::engine::general_purpose::STANDARD;
    let text = vtu(&TWO, &[(9, &[0, 1, 4, 3]), (9, &[1, 2, 5, 4])], &[]);
    let conn = [0u64, 1, 4, 3, 1, 2, 5, 4];
    let cells = [[0, 1, 4, 3], [1, 2, 5, 4]];
    let types = [
        ("Int8", 1),
        ("Char", 1),
        ("UInt8", 1),
        ("UChar", 1),
        ("Int16", 2),
        ("UInt16", 2),
        ("Int32", 4),
        ("UInt32", 4),
        ("Int64", 8),
        ("UInt64", 8),
    ];
    for (ty, size) in types {
        let ascii = with_connectivity(
            &text,
            &format!(
                "<DataArray type=\"{ty}\" Name=\"connectivity\" format=\"ascii\">0 1 4 3 1 2 5 \
                 4</DataArray>"
            ),
        );
        let read = read_str(&ascii).unwrap_or_else(|e| panic!("{ty}: {e}"));
        assert_eq!(read.mesh.cells(), &cells, "{ty}");
        for big in [false, true] {
            let n = (conn.len() * size) as u32;
            let mut block = if big {
                n.to_be_bytes()
            } else {
                n.to_le_bytes()
            }
            .to_vec();
            for c in conn {
                let le = c.to_le_bytes();
                if big {
                    block.extend(le[..size].iter().rev());
                } else {
                    block.extend(&le[..size]);
                }
            }
            let mut binary = with_connectivity(
                &text,
                &format!(
                    "<DataArray type=\"{ty}\" Name=\"connectivity\" format=\"binary\">{}</DataArray>",
                    b64.encode(&block)
                ),
            );
            if big {
                binary = binary.replacen(
                    "version=\"0.1\"",
                    "version=\"0.1\" byte_order=\"BigEndian\"",
                    1,
                );
            }
            let read = read_str(&binary).unwrap_or_else(|e| panic!("{ty} big {big}: {e}"));
            assert_eq!(read.mesh.cells(), &cells, "{ty} big {big}");
        }
    }
    // A block whose header gives another size than the piece's counts.
    let mut block = 28u32.to_le_bytes().to_vec();
    block.extend(conn.iter().flat_map(|&c| (c as u32).to_le_bytes()));
    let short = with_connectivity(
        &text,
        &format!(
            "<DataArray type=\"UInt32\" Name=\"connectivity\" format=\"binary\">{}</DataArray>",
            b64.encode(&block)
        ),
    );
    let m = parse_message(&read_str(&short).unwrap_err());
    assert!(
        m.contains("expected 32 bytes of data, the block header says 28"),
        "{m}"
    );
    for ty in ["Float32", "Float64"] {
        let float = with_connectivity(
            &text,
            &format!(
                "<DataArray type=\"{ty}\" Name=\"connectivity\" format=\"ascii\">0 1 4 3 1 2 5 4</DataArray>"
            ),
        );
        let m = parse_message(&read_str(&float).unwrap_err());
        assert!(
            m.contains("\"connectivity\": must have an integer type"),
            "{m}"
        );
    }
    // Text in a CDATA section is the array's text.
    let cdata = with_connectivity(
        &text,
        "<DataArray type=\"Int32\" Name=\"connectivity\" format=\"ascii\">0 1 4 3<![CDATA[ 1 2 5 \
         4]]></DataArray>",
    );
    assert_eq!(read_str(&cdata).unwrap().mesh.cells(), &cells);
}

/// A cell that is not a quadrilateral is refused by its VTK name and number.
#[test]
fn crafted_vtu_names_the_cell_type_it_refuses() {
    for (t, name) in [
        (5, "triangle"),
        (6, "triangle strip"),
        (7, "polygon"),
        (8, "pixel"),
        (10, "tetrahedron"),
        (11, "voxel"),
        (12, "hexahedron"),
        (13, "wedge"),
        (14, "pyramid"),
        (22, "quadratic triangle"),
        (23, "quadratic (8-node) quad"),
        (28, "biquadratic (9-node) quad"),
        (69, "Lagrange triangle"),
        (70, "Lagrange quadrilateral"),
        (99, "non-quadrilateral cell"),
    ] {
        let text = vtu(&TWO, &[(9, &[0, 1, 4, 3]), (t, &[1, 2, 5, 4])], &[]);
        let m = parse_message(&read_str(&text).unwrap_err());
        assert!(
            m.contains(&format!(
                "cell 1 is a {name} (VTK type {t}); only quadrilaterals"
            )),
            "{m}"
        );
    }
}

/// More than one `<Piece>`, a wrong number of components, an offset below the one before it and
/// appended data without its closing tag are refused.
#[test]
fn crafted_vtu_structure_errors() {
    let text = vtu(&TWO, &[(9, &[0, 1, 4, 3]), (9, &[1, 2, 5, 4])], &[]);
    assert!(read_str(&text).is_ok());
    let two = text.replacen(
        "</UnstructuredGrid>",
        "<Piece NumberOfPoints=\"0\" NumberOfCells=\"0\"></Piece>\n</UnstructuredGrid>",
        1,
    );
    let m = parse_message(&read_str(&two).unwrap_err());
    assert!(m.contains("more than one <Piece>"), "{m}");
    // A vertex index one past the last point.
    let past = vtu(&TWO, &[(9, &[0, 1, 4, 6])], &[]);
    let err = read_str(&past).unwrap_err();
    let (place, error) = invalid(&err);
    assert_eq!(place, "cell 0");
    assert!(
        matches!(
            error,
            MeshError::VertexOutOfRange {
                cell: 0,
                vertex: 6,
                num_vertices: 6
            }
        ),
        "{error}"
    );
    let none = text.replacen("NumberOfComponents=\"3\"", "NumberOfComponents=\"0\"", 1);
    assert_ne!(none, text);
    let m = parse_message(&read_str(&none).unwrap_err());
    assert!(m.contains("invalid NumberOfComponents"), "{m}");
    // Points of 2 components are read (some tools drop z); 1 or 4 are refused.
    let mut flat = text.replacen("NumberOfComponents=\"3\"", "NumberOfComponents=\"2\"", 1);
    for p in TWO {
        flat = flat.replacen(
            &format!("{} {} 0\n", p[0], p[1]),
            &format!("{} {}\n", p[0], p[1]),
            1,
        );
    }
    assert_eq!(
        read_str(&flat).unwrap().mesh.vertices(),
        read_str(&text).unwrap().mesh.vertices()
    );
    for k in [1, 4] {
        let odd = text.replacen(
            "NumberOfComponents=\"3\"",
            &format!("NumberOfComponents=\"{k}\""),
            1,
        );
        let m = parse_message(&read_str(&odd).unwrap_err());
        assert!(m.contains("points must have 2 or 3 components"), "{k}: {m}");
    }
    // An offset below the one before it.
    let three = vtu(
        &TWO,
        &[(9, &[0, 1, 4, 3]), (1, &[2]), (9, &[1, 2, 5, 4])],
        &[],
    );
    assert!(read_str(&three).is_ok());
    let back = three.replacen("4 5 9 ", "4 3 9 ", 1);
    assert_ne!(back, three);
    let m = parse_message(&read_str(&back).unwrap_err());
    assert!(m.contains("cell 1: offset 3 is not between 4 and 9"), "{m}");
    // A compressed block whose header claims more blocks than the text holds.
    {
        use base64::Engine as _;
        let b64 = base64::engine::general_purpose::STANDARD;
        let start = text.find("<Points>").unwrap();
        let end = start + text[start..].find("</Points>").unwrap();
        let header = b64.encode([1000u32, 64, 0].map(u32::to_le_bytes).concat());
        let claims = format!(
            "{}<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" \
             format=\"binary\">{header}</DataArray>\n{}",
            &text[..start],
            &text[end..]
        )
        .replacen(
            "version=\"0.1\"",
            "version=\"0.1\" compressor=\"vtkZLibDataCompressor\"",
            1,
        );
        let m = parse_message(&read_str(&claims).unwrap_err());
        assert!(
            m.contains("the compressed block header is cut short"),
            "{m}"
        );
    }
    let mesh = disk(Point2::origin(), 1.0, 1).unwrap();
    let u = vec![0.5; mesh.num_vertices()];
    for raw in [true, false] {
        let bytes = appended(&mesh, &u, raw, false);
        let at = bytes
            .windows(15)
            .position(|w| w == b"</AppendedData>")
            .unwrap();
        let cut = [&bytes[..at], &bytes[at + 15..]].concat();
        let m = parse_message(&read_vtu_bytes(&cut, Path::new("cut.vtu")).unwrap_err());
        assert!(
            m.contains("the file ends inside <AppendedData>"),
            "raw {raw}: {m}"
        );
    }
}

/// The writer reports its format, and its ASCII integer arrays hold eight cells a line.
#[test]
fn vtu_writer_format_and_ascii_lines() {
    assert_eq!(VtuWriter::new(VtuFormat::Ascii).format(), VtuFormat::Ascii);
    assert_eq!(
        VtuWriter::new(VtuFormat::Binary).format(),
        VtuFormat::Binary
    );
    let mesh = rectangle([0.0, 0.0], [1.0, 1.0], 5, 4).unwrap();
    let mut w = VtuWriter::new(VtuFormat::Ascii);
    let text = String::from_utf8(w.render(&mesh, &[]).unwrap().to_vec()).unwrap();
    let lines = |name: &str| -> Vec<usize> {
        let start = text.find(&format!("Name=\"{name}\"")).unwrap();
        let body = &text[start..];
        let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
        body.lines()
            .map(|l| l.split_whitespace().count())
            .filter(|&n| n > 0)
            .collect()
    };
    assert_eq!(lines("connectivity"), [32, 32, 16]);
    assert_eq!(lines("offsets"), [8, 8, 4]);
    assert_eq!(lines("types"), [8, 8, 4]);
}

/// Rewrites one of our ASCII-free binary files into the appended layout ParaView writes.
fn appended(mesh: &QuadMesh, u: &[f64], raw: bool, compress: bool) -> Vec<u8> {
    appended_with(mesh, u, raw, compress, false)
}

/// As [`appended`]; `big` writes big-endian data with UInt64 headers instead of little-endian
/// data with UInt32 headers.
fn appended_with(mesh: &QuadMesh, u: &[f64], raw: bool, compress: bool, big: bool) -> Vec<u8> {
    let word = |x: usize| {
        if big {
            (x as u64).to_be_bytes().to_vec()
        } else {
            (x as u32).to_le_bytes().to_vec()
        }
    };
    let f = |x: f64| {
        if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    let i = |x: i32| {
        if big {
            x.to_be_bytes()
        } else {
            x.to_le_bytes()
        }
    };
    use base64::Engine as _;
    use std::io::Write as _;
    let b64 = base64::engine::general_purpose::STANDARD;
    let pts: Vec<u8> = mesh
        .vertices()
        .iter()
        .flat_map(|p| [p.x, p.y, 0.0])
        .flat_map(f)
        .collect();
    let conn: Vec<u8> = mesh
        .cells()
        .iter()
        .flatten()
        .flat_map(|&v| i(v as i32))
        .collect();
    let offs: Vec<u8> = (1..=mesh.num_cells())
        .flat_map(|c| i(4 * c as i32))
        .collect();
    let types: Vec<u8> = vec![9; mesh.num_cells()];
    let uu: Vec<u8> = u.iter().flat_map(|&x| f(x)).collect();
    let mut payload = Vec::new();
    let mut offsets = Vec::new();
    for data in [&uu, &pts, &conn, &offs, &types] {
        offsets.push(payload.len());
        let block = if compress {
            // Blocks of 64 bytes, so most arrays span several.
            let chunks: Vec<&[u8]> = data.chunks(64).collect();
            let compressed: Vec<Vec<u8>> = chunks
                .iter()
                .map(|c| {
                    let mut e =
                        flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                    e.write_all(c).unwrap();
                    e.finish().unwrap()
                })
                .collect();
            let last = data.len() % 64;
            let mut header: Vec<usize> = vec![chunks.len(), 64, last];
            header.extend(compressed.iter().map(Vec::len));
            let h: Vec<u8> = header.iter().flat_map(|&x| word(x)).collect();
            let body: Vec<u8> = compressed.concat();
            if raw {
                [h, body].concat()
            } else {
                format!("{}{}", b64.encode(h), b64.encode(body)).into_bytes()
            }
        } else {
            let h = word(data.len());
            // ParaView encodes header and data separately.
            if raw {
                [h, data.clone()].concat()
            } else {
                format!("{}{}", b64.encode(h), b64.encode(data)).into_bytes()
            }
        };
        payload.extend(block);
    }
    let comp = if compress {
        " compressor=\"vtkZLibDataCompressor\""
    } else {
        ""
    };
    let enc = if raw { "raw" } else { "base64" };
    let (order, header) = if big {
        ("BigEndian", "UInt64")
    } else {
        ("LittleEndian", "UInt32")
    };
    let mut s = format!(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"UnstructuredGrid\" version=\"1.0\" byte_order=\"{order}\" header_type=\"{header}\"{comp}>\n<UnstructuredGrid>\n<Piece NumberOfPoints=\"{}\" NumberOfCells=\"{}\">\n",
        mesh.num_vertices(),
        mesh.num_cells()
    );
    let _ = write!(
        s,
        "<PointData Scalars=\"u\">\n<DataArray type=\"Float64\" Name=\"u\" format=\"appended\" RangeMin=\"0\" RangeMax=\"1\" offset=\"{}\"/>\n</PointData>\n<CellData>\n</CellData>\n\
<Points>\n<DataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\" format=\"appended\" offset=\"{}\">\n<InformationKey name=\"L2_NORM_RANGE\"/>\n</DataArray>\n</Points>\n\
<Cells>\n<DataArray type=\"Int32\" Name=\"connectivity\" format=\"appended\" offset=\"{}\"/>\n<DataArray type=\"Int32\" Name=\"offsets\" format=\"appended\" offset=\"{}\"/>\n\
<DataArray type=\"UInt8\" Name=\"types\" format=\"appended\" offset=\"{}\"/>\n</Cells>\n</Piece>\n</UnstructuredGrid>\n<AppendedData encoding=\"{enc}\">\n   _",
        offsets[0], offsets[1], offsets[2], offsets[3], offsets[4]
    );
    let mut bytes = s.into_bytes();
    bytes.extend(payload);
    bytes.extend(b"\n</AppendedData>\n</VTKFile>\n");
    bytes
}

#[test]
fn reads_appended_data_raw_and_base64_compressed_or_not() {
    let mesh = disk(Point2::origin(), 1.0, 2).unwrap();
    let u: Vec<f64> = mesh.vertices().iter().map(|p| p.x - 2.0 * p.y).collect();
    for raw in [true, false] {
        for compress in [false, true] {
            let bytes = appended(&mesh, &u, raw, compress);
            let big = appended_with(&mesh, &u, raw, compress, true);
            let read_big = read_vtu_bytes(&big, Path::new("big.vtu")).unwrap();
            assert_eq!(bits(read_big.mesh.vertices()), bits(mesh.vertices()));
            assert_eq!(fbits(read_big.point_scalar("u").unwrap()), fbits(&u));
            let read = read_vtu_bytes(&bytes, Path::new("appended.vtu"))
                .unwrap_or_else(|e| panic!("raw {raw} compress {compress}: {e}"));
            assert_eq!(bits(read.mesh.vertices()), bits(mesh.vertices()));
            assert_eq!(read.mesh.cells(), mesh.cells());
            assert_eq!(fbits(read.point_scalar("u").unwrap()), fbits(&u));
            // Truncated inside the appended data.
            let cut = &bytes[..bytes.len() - 60];
            let err = read_vtu_bytes(cut, Path::new("appended.vtu")).unwrap_err();
            assert!(err.to_string().contains("truncated"), "{err}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]
    #[test]
    fn vtu_round_trip_random(
        nx in 1usize..6,
        ny in 1usize..6,
        x0 in -1e3f64..1e3,
        y0 in -1e3f64..1e3,
        wx in 1e-3f64..1e3,
        wy in 1e-3f64..1e3,
        seed_values in prop::collection::vec(any::<f64>().prop_filter("finite", |x| x.is_finite()), 36),
        ascii in any::<bool>(),
        jitter in prop::collection::vec((-0.25f64..0.25, -0.25f64..0.25), 36),
    ) {
        // A rectangle with every vertex moved by up to a quarter cell: arbitrary coordinates.
        let grid = rectangle([x0, y0], [x0 + wx, y0 + wy], nx, ny).unwrap();
        let (hx, hy) = (wx / nx as f64, wy / ny as f64);
        let moved = grid
            .vertices()
            .iter()
            .zip(&jitter)
            .map(|(p, (jx, jy))| Point2::new(p.x + jx * hx, p.y + jy * hy))
            .collect();
        let mesh = QuadMesh::new(moved, grid.cells().to_vec()).unwrap();
        let n = mesh.num_vertices();
        let u: Vec<f64> = (0..n).map(|i| seed_values[i % 36]).collect();
        let w: Vec<Vector2<f64>> = (0..n).map(|i| Vector2::new(seed_values[(i + 7) % 36], seed_values[(i + 3) % 36])).collect();
        let c: Vec<f64> = (0..mesh.num_cells()).map(|i| seed_values[(i * 5) % 36]).collect();
        let format = if ascii { VtuFormat::Ascii } else { VtuFormat::Binary };
        let mut writer = VtuWriter::new(format);
        let bytes = writer
            .render(&mesh, &[Field::point_scalar("u", &u), Field::point_vector("w", &w), Field::cell_scalar("c", &c)])
            .unwrap()
            .to_vec();
        let read = read_vtu_bytes(&bytes, Path::new("random.vtu")).unwrap();
        prop_assert_eq!(bits(read.mesh.vertices()), bits(mesh.vertices()));
        prop_assert_eq!(read.mesh.cells(), mesh.cells());
        prop_assert_eq!(fbits(read.point_scalar("u").unwrap()), fbits(&u));
        let rw = read.point_vector("w").unwrap();
        prop_assert_eq!(rw.iter().map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<_>>(),
                        w.iter().map(|v| [v.x.to_bits(), v.y.to_bits()]).collect::<Vec<_>>());
        prop_assert_eq!(fbits(&read.cell_field("c").unwrap().values), fbits(&c));
    }
}

// --------------------------------------------------------------------------------------------
// Gmsh.

/// MSH 4.1: the two squares of `TWO` (node tags 10..15, the second element clockwise), with
/// geometry points, boundary lines and a node (99) that no quad uses.
const MSH41: &str = "$MeshFormat
4.1 0 8
$EndMeshFormat
$PhysicalNames
1
2 1 \"domain $EndNodes in a name\"
$EndPhysicalNames
$Entities
1 0 0 1
1 0 0 0 0
1 0 0 0 2 1 0 0 1 1
$EndEntities
$Nodes
3 7 10 99
0 1 0 1
99
7 7 0
1 1 0 2
10
11
0 0 0
1 0 0
2 1 0 4
12
13
14
15
2 0 0
0 1 0
1 1 0
2 1 0
$EndNodes
$Elements
3 4 1 4
0 1 15 1
1 99
1 1 1 1
2 10 11
2 1 3 2
3 10 11 14 13
4 11 14 15 12
$EndElements
";

/// MSH 2.2: the same mesh.
const MSH22: &str = "$MeshFormat
2.2 0 8
$EndMeshFormat
$Nodes
7
10 0 0 0
11 1 0 0
12 2 0 0
13 0 1 0
14 1 1 0
15 2 1 0
99 7 7 0
$EndNodes
$Elements
4
1 15 2 0 1 99
2 1 2 0 1 10 11
3 3 2 1 1 10 11 14 13
4 3 2 1 1 11 14 15 12
$EndElements
";

fn msh(text: &str) -> Result<ReadMesh, MeshError> {
    read_msh_str(text, Path::new("crafted.msh"))
}

#[test]
fn reads_gmsh_41_and_22() {
    for text in [MSH41, MSH22] {
        let read = msh(text).unwrap();
        let m = &read.mesh;
        assert_eq!(
            (m.num_cells(), m.num_vertices(), m.num_boundary_edges()),
            (2, 6, 6)
        );
        assert!((m.area() - 2.0).abs() < 1e-15);
        assert_eq!(m.vertices()[..], TWO.map(|p| Point2::new(p[0], p[1]))[..]);
        assert_eq!(read.reoriented, [1]);
        // The clockwise element and the unused node.
        assert_eq!(read.warnings.len(), 2, "{:?}", read.warnings);
        assert!(
            read.warnings.iter().any(|w| w.contains("element 4 (line")),
            "{:?}",
            read.warnings
        );
        assert!(read.point_fields.is_empty());
        // The 4.1 file names a group (with "$EndNodes" in its name) but puts no element in
        // it; its quadrangles are of entity 1. The 2.2 file's are of group 1, entity 1; its
        // line, of no group (0), marks no boundary edge.
        let v41 = text.contains("$PhysicalNames");
        let names = [PhysicalName {
            dim: 2,
            tag: 1,
            name: "domain $EndNodes in a name".into(),
        }];
        assert_eq!(read.physical_names, if v41 { &names[..] } else { &[] });
        assert_eq!(read.cell_scalar("gmsh:geometrical"), Some(&[1.0, 1.0][..]));
        let physical = read.cell_scalar("gmsh:physical");
        assert_eq!(physical, if v41 { None } else { Some(&[1.0, 1.0][..]) });
        assert_eq!(read.boundary_ids, [None; 6]);
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("two.msh");
    std::fs::write(&path, MSH22).unwrap();
    assert_eq!(read_msh(&path).unwrap().mesh.num_cells(), 2);
    assert_eq!(read_mesh(&path).unwrap().mesh.num_cells(), 2);
    let obj = dir.path().join("two.obj");
    let err = read_mesh(&obj).unwrap_err();
    assert!(matches!(err, MeshError::NotAMeshFile { ref path, .. } if *path == obj));
    assert_eq!(
        err.to_string(),
        format!(
            "{}: unknown extension (expected .vtu or .msh)",
            obj.display()
        )
    );
    let err = read_mesh(dir.path()).unwrap_err();
    assert_eq!(
        err.to_string(),
        format!("{}: a directory, not a mesh file", dir.path().display())
    );
    let err = read_msh(dir.path().join("missing.msh")).unwrap_err();
    assert!(matches!(err, MeshError::Io { .. }));
}

/// Physical groups of a 2×1 mesh, as MSH 2.2 and 4.1: the quadrangles in groups 5 and 6, the
/// left edge in group 10 ("left"), the two bottom edges in 11 ("bottom"), the shared edge in
/// 12 (an interface, dropped with a warning), a top edge in no group. The 2.2 file also marks
/// the left edge again with group 11 (the first line keeps it, with a warning); in the 4.1 file
/// the left surface is in no group (0) and the right one in groups 6 and 7 (the first is
/// kept, with a warning).
const GROUPS_22: &str = "$MeshFormat
2.2 0 8
$EndMeshFormat
$PhysicalNames
3
1 10 \"left\"
1  11   \"bottom\"
2 5 \"tissue\"
$EndPhysicalNames
$Nodes
6
10 0 0 0
11 1 0 0
12 2 0 0
13 0 1 0
14 1 1 0
15 2 1 0
$EndNodes
$Elements
8
1 1 2 10 1 10 13
2 1 2 11 2 10 11
3 8 2 11 2 11 12 16
4 1 2 12 3 11 14
5 1 2 11 2 13 10
6 1 2 0 4 14 15
7 3 2 5 1 10 11 14 13
8 3 2 6 2 11 12 15 14
$EndElements
";

const GROUPS_41: &str = "$MeshFormat
4.1 0 8
$EndMeshFormat
$Entities
0 4 2 0
1 0 0 0 0 1 0 1 10 0
2 0 0 0 2 0 0 1 11 0
3 1 0 0 1 1 0 1 12 0
4 1 1 0 2 1 0 0 0
1 0 0 0 1 1 0 0 0
2 1 0 0 2 1 0 2 6 7 0
$EndEntities
$Nodes
1 6 10 15
2 1 0 6
10
11
12
13
14
15
0 0 0
1 0 0
2 0 0
0 1 0
1 1 0
2 1 0
$EndNodes
$Elements
6 7 1 8
1 1 1 1
1 10 13
1 2 1 2
2 10 11
3 11 12
1 3 1 1
4 11 14
1 4 1 1
6 14 15
2 1 3 1
7 10 11 14 13
2 2 3 1
8 11 12 15 14
$EndElements
";

#[test]
fn reads_gmsh_physical_groups() {
    for (text, left_cell, warning) in [
        (GROUPS_22, 5.0, "cover a boundary edge that an earlier line"),
        (
            GROUPS_41,
            0.0,
            "entities of several physical groups keep the first: entity 2 (dimension 2): [6, 7]",
        ),
    ] {
        let read = msh(text).unwrap();
        let m = &read.mesh;
        assert_eq!(
            read.cell_scalar("gmsh:physical"),
            Some(&[left_cell, 6.0][..])
        );
        assert_eq!(read.cell_scalar("gmsh:geometrical"), Some(&[1.0, 2.0][..]));
        // Each boundary edge's group, by where the edge is.
        assert_eq!(read.boundary_ids.len(), m.num_boundary_edges());
        for (e, id) in m.boundary_edges().iter().zip(&read.boundary_ids) {
            let [a, b] = e.vertices.map(|v| m.vertices()[v]);
            let want = if a.x == 0.0 && b.x == 0.0 {
                Some(10)
            } else if a.y == 0.0 && b.y == 0.0 {
                Some(11)
            } else {
                None
            };
            assert_eq!(*id, want, "edge {a} – {b}");
        }
        assert_eq!(read.warnings.len(), 2, "{:?}", read.warnings);
        assert!(
            read.warnings.iter().any(|w| w
                .starts_with("1 line element(s) of a physical group lie on no boundary edge")
                && w.ends_with(": 4")),
            "{:?}",
            read.warnings
        );
        assert!(
            read.warnings
                .iter()
                .any(|w| w == warning || w.contains(warning) && text == GROUPS_22),
            "{:?}",
            read.warnings
        );
    }
    let names = msh(GROUPS_22).unwrap().physical_names;
    let tags: Vec<(u8, i64, &str)> = names
        .iter()
        .map(|n| (n.dim, n.tag, n.name.as_str()))
        .collect();
    assert_eq!(tags, [(1, 10, "left"), (1, 11, "bottom"), (2, 5, "tissue")]);
    // Malformed groups: a name without quotes, a dimension out of range, a line of one node,
    // an entity without its physical tags.
    for (from, to, needle) in [
        (
            "1 10 \"left\"",
            "1 10 left",
            "expected a name in double quotes",
        ),
        (
            "1 10 \"left\"",
            "4 10 \"left\"",
            "dimension 4 is not 0 to 3",
        ),
        (
            "1 1 2 10 1 10 13",
            "1 1 2 10 1 10",
            "is a line (type 1) but lists 1 node(s)",
        ),
    ] {
        let m = msh_message(&GROUPS_22.replace(from, to));
        assert!(m.contains(needle), "{m}");
    }
    let m = msh_message(&GROUPS_41.replace("1 0 0 0 0 1 0 1 10 0", "1 0 0 0 0 1 0"));
    assert!(
        m.contains("entity: expected at least 8 numbers, found 7"),
        "{m}"
    );
}

fn msh_message(text: &str) -> String {
    parse_message(&msh(text).unwrap_err())
}

/// Sections the reader does not know are skipped whole (their lines are not read as
/// sections), `$Entities` in a 2.x file among them; a stray `$End…` and a file that ends inside
/// a section are errors at the right line.
#[test]
fn gmsh_sections_skipped_and_misplaced() {
    let after_format =
        |extra: &str| MSH22.replacen("$EndMeshFormat\n", &format!("$EndMeshFormat\n{extra}"), 1);
    let plain = msh(MSH22).unwrap();
    for extra in [
        "$Comments\nsome words\n$Nodes\n$EndNodes\n\n1 2 3\n$EndComments\n",
        "$Comments\n$EndComments\n",
        // MSH 2.x has no entities: the section is skipped, not parsed as 4.1's.
        "$Entities\nnot entities at all\n$EndEntities\n",
    ] {
        let read = msh(&after_format(extra)).unwrap();
        assert_eq!(read.mesh.vertices(), plain.mesh.vertices(), "{extra}");
        assert_eq!(read.mesh.cells(), plain.mesh.cells(), "{extra}");
    }
    assert_eq!(
        msh_message(&after_format("$EndNodes\n")),
        "line 4: $EndNodes without a matching opening"
    );
    // The line of a truncation is the file's last.
    for (text, section) in [
        (format!("{MSH22}$Comments\nabc\n"), "Comments"),
        (
            MSH41[..MSH41.rfind("$EndNodes").unwrap()].to_string(),
            "Nodes",
        ),
        (format!("{MSH22}$Comments\nabc\n\n  \n"), "Comments"),
    ] {
        assert_eq!(
            msh_message(&text),
            format!(
                "line {}: the file ends inside ${section} (truncated?)",
                text.lines().count()
            )
        );
    }
}

/// MSH 2.2 element lines: the tags are as many as announced (one tag is the physical group
/// alone, with no entity), a line of three numbers is a type without nodes, and a repeated line
/// of the same group on an edge is no conflict.
#[test]
fn gmsh_22_element_tags() {
    let one_tag = MSH22
        .replace("3 3 2 1 1 10 11 14 13", "3 3 1 1 10 11 14 13")
        .replace("4 3 2 1 1 11 14 15 12", "4 3 1 7 11 14 15 12");
    let read = msh(&one_tag).unwrap();
    assert_eq!(read.cell_scalar("gmsh:physical"), Some(&[1.0, 7.0][..]));
    assert_eq!(read.cell_scalar("gmsh:geometrical"), None);
    assert_eq!(
        msh_message(&MSH22.replace("1 15 2 0 1 99", "1 3 0")),
        "line 16: element 1 is a quadrangle (type 3) but lists 0 nodes, not 4"
    );
    assert_eq!(
        msh_message(&MSH22.replace("1 15 2 0 1 99", "1 15")),
        "line 16: element: expected tag, type and number of tags"
    );
    // The bottom edge 10–11 again, reversed, in the same group 11: still one conflict (the
    // left edge's).
    let again = GROUPS_22
        .replace("$Elements\n8\n", "$Elements\n9\n")
        .replace("$EndElements", "9 1 2 11 2 11 10\n$EndElements");
    let read = msh(&again).unwrap();
    let conflicts: Vec<&String> = read
        .warnings
        .iter()
        .filter(|w| w.contains("cover a boundary edge"))
        .collect();
    assert_eq!(conflicts.len(), 1, "{:?}", read.warnings);
    assert!(
        conflicts[0].starts_with("1 line element(s)"),
        "{}",
        conflicts[0]
    );
}

/// Every element type that is not a quadrangle, a line or a point is refused by its name.
#[test]
fn gmsh_names_every_refused_element_type() {
    for (ty, name) in [
        (2, "3-node triangle"),
        (4, "4-node tetrahedron"),
        (5, "8-node hexahedron"),
        (6, "6-node prism"),
        (7, "5-node pyramid"),
        (9, "6-node triangle"),
        (10, "9-node quadrangle"),
        (11, "10-node tetrahedron"),
        (12, "27-node hexahedron"),
        (16, "8-node quadrangle"),
        (17, "20-node hexahedron"),
        (20, "high-order triangle"),
        (25, "high-order triangle"),
        (36, "high-order quadrangle"),
        (37, "high-order quadrangle"),
        (13, "element of unsupported type"),
        (99, "element of unsupported type"),
    ] {
        let text = MSH22.replace(
            "4 3 2 1 1 11 14 15 12",
            &format!("4 {ty} 2 1 1 11 14 15 12"),
        );
        assert_eq!(
            msh_message(&text),
            format!(
                "line 19: element 4 is a {name} (Gmsh type {ty}); only 4-node quadrangles \
                 (type 3) are supported"
            )
        );
    }
}

#[test]
fn gmsh_errors() {
    // Truncated at every line boundary of both formats: always a parse error naming a line.
    for text in [MSH41, MSH22] {
        let ends: Vec<usize> = text.match_indices('\n').map(|(i, _)| i).collect();
        for &e in &ends[..ends.len() - 1] {
            let m = msh_message(&text[..e]);
            assert!(m.starts_with("line "), "{m}");
        }
    }
    assert!(
        msh_message(&MSH41[..MSH41.rfind("$EndNodes").unwrap()]).contains("ends inside $Nodes")
    );
    assert!(
        msh_message(&MSH22.replace("4 3 2 1 1 11 14 15 12", "4 3 2 1 1 11 14 15"))
            .contains("line 19: element 4 is a quadrangle (type 3) but lists 3 nodes")
    );

    // Garbage and unsupported files.
    assert!(msh_message("").contains("not a Gmsh file"));
    assert!(msh_message("hello\n").contains("line 1: unexpected"));
    assert!(msh_message(&MSH22.replace("2.2 0 8", "2.2 1 8")).contains("binary"));
    assert!(
        msh_message(&MSH22.replace("2.2 0 8", "4 0 8")).contains("MSH format 4 is not supported")
    );
    assert!(msh_message(&MSH22.replace("12 2 0 0", "12 2 zero 0")).contains("line 8:"));
    assert!(
        msh_message(&MSH22.replace("11 1 0 0", "10 1 0 0")).contains("node 10 is defined twice")
    );
    assert!(msh_message(&MSH41.replace("3 7 10 99", "3 8 10 99")).contains("announces 8 nodes"));
    // Counts at the edge of u64 are errors, not overflows (debug builds check the arithmetic).
    let m = msh_message(&MSH22.replace("1 15 2 0 1 99", "1 15 18446744073709551615 0 1 99"));
    assert!(m.contains("line 16: element 1: fewer than the"), "{m}");
    let m = msh_message(&MSH41.replace("0 1 0 1\n", "18446744073709551615 1 1 1\n"));
    assert!(m.starts_with("line "), "{m}");

    // Node references out of range.
    let m = msh_message(&MSH22.replace("11 14 15 12", "11 14 15 77"));
    assert!(
        m.contains("line 19: element 4 refers to node 77, which is not in $Nodes"),
        "{m}"
    );
    let m = msh_message(&MSH41.replace("4 11 14 15 12", "4 11 14 15 0"));
    assert!(m.contains("element 4 refers to node 0"), "{m}");

    // Non-quad elements name the element.
    let m = msh_message(&MSH22.replace("4 3 2 1 1 11 14 15 12", "4 2 2 1 1 11 15 12"));
    assert!(
        m.contains("line 19: element 4 is a 3-node triangle (Gmsh type 2)"),
        "{m}"
    );
    let m = msh_message(&MSH41.replace("2 1 3 2", "2 1 10 2"));
    assert!(
        m.contains("element 3 is a 9-node quadrangle (Gmsh type 10)"),
        "{m}"
    );

    // Duplicate, degenerate, disconnected.
    let err = msh(&MSH22.replace("11 14 15 12", "14 13 10 11")).unwrap_err();
    let (place, inner) = invalid(&err);
    assert_eq!(place, "element 3 (line 18) and element 4 (line 19)");
    assert!(matches!(inner, MeshError::DuplicateCell { .. }), "{inner}");
    let err = msh(&MSH22.replace("15 2 1 0", "15 1.5 0.5 0")).unwrap_err();
    let (place, inner) = invalid(&err);
    assert_eq!(place, "element 4 (line 19)");
    assert!(matches!(inner, MeshError::DegenerateCell { .. }), "{inner}");
    let far = MSH22
        .replace("12 2 0 0", "12 9 0 0")
        .replace("15 2 1 0", "15 9 1 0")
        .replace("4 3 2 1 1 11 14 15 12", "4 3 2 1 1 16 12 15 17");
    let far = far.replace("7\n10 0 0 0", "9\n16 8 0 0\n17 8 1 0\n10 0 0 0");
    let err = msh(&far).unwrap_err();
    let (place, inner) = invalid(&err);
    assert!(place.starts_with("element 4 (line"), "{place}");
    assert!(matches!(inner, MeshError::Disconnected { .. }), "{inner}");
    assert!(err.to_string().contains("disconnected"), "{err}");

    // Non-planar.
    assert!(msh_message(&MSH22.replace("14 1 1 0", "14 1 1 1")).contains("planar"));
}

/// The meshio check of `.ci/run` on files this crate writes, when `MOTILE_MESHIO_PYTHON` names
/// a Python with meshio (`.ci/run` sets it); otherwise the files are only written.
#[test]
fn files_for_the_meshio_check() {
    let dir = tempfile::tempdir().unwrap();
    let (vtu, pvd) = write_sample(dir.path());
    if let Ok(python) = std::env::var("MOTILE_MESHIO_PYTHON") {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.ci/check_meshio.py");
        let status = std::process::Command::new(python)
            .arg(script)
            .arg(&vtu)
            .arg(&pvd)
            .status()
            .unwrap();
        assert!(status.success());
    }
}

/// A binary `.vtu` of the refined disk with fields and a 3-step `.pvd` (ASCII and binary steps).
fn write_sample(dir: &Path) -> (PathBuf, PathBuf) {
    let d = refined_disk();
    let vtu = dir.join("disk.vtu");
    write_vtu(&vtu, &d.mesh, &fields(&d), VtuFormat::Binary).unwrap();
    let pvd_path = dir.join("series.pvd");
    let mut pvd = PvdWriter::create(&pvd_path).unwrap();
    for (k, format) in [VtuFormat::Ascii, VtuFormat::Binary, VtuFormat::Binary]
        .into_iter()
        .enumerate()
    {
        let mut w = VtuWriter::new(format);
        pvd.write_step(
            k as f64 * 0.5,
            &format!("series_{k}.vtu"),
            &mut w,
            &d.mesh,
            &fields(&d),
        )
        .unwrap();
    }
    (vtu, pvd_path)
}

// Files written by Gmsh 4.15 (`gmsh` from PyPI): a unit disk meshed with Frontal-Delaunay for
// quads and full-quad blossom recombination, saved as MSH 4.1 and 2.2 (with physical groups
// and boundary lines), and a transfinite 2×1 rectangle saved as MSH 4.1 with parametric
// coordinates.

const GMSH_DISK_41: &str = include_str!("data/gmsh_disk_41.msh.txt");
const GMSH_DISK_22: &str = include_str!("data/gmsh_disk_22.msh.txt");
const GMSH_RECT_PARAMETRIC_41: &str = include_str!("data/gmsh_rect_parametric_41.msh.txt");

#[test]
fn reads_gmsh_written_files() {
    let a = msh(GMSH_DISK_41).unwrap();
    let b = msh(GMSH_DISK_22).unwrap();
    for read in [&a, &b] {
        let m = &read.mesh;
        assert_eq!(m.num_cells(), 52);
        // An inscribed polygon: a little less than π, and every boundary node on the circle.
        assert!(
            m.area() < std::f64::consts::PI && m.area() > 3.0,
            "{}",
            m.area()
        );
        for (v, p) in m.vertices().iter().enumerate() {
            if m.is_boundary_vertex(v) {
                assert!((p.coords.norm() - 1.0).abs() < 1e-12, "{p}");
            }
        }
        assert!(m.quality().min_jacobian > 0.0);
    }
    // Both versions hold the same mesh and groups: the surface "cell" (1), and the circle
    // "membrane" (2), whose lines mark every boundary edge.
    for read in [&a, &b] {
        assert_eq!(
            read.physical_names,
            [
                PhysicalName {
                    dim: 1,
                    tag: 2,
                    name: "membrane".into()
                },
                PhysicalName {
                    dim: 2,
                    tag: 1,
                    name: "cell".into()
                }
            ]
        );
        assert_eq!(read.cell_scalar("gmsh:physical"), Some(&[1.0; 52][..]));
        assert_eq!(
            read.boundary_ids,
            vec![Some(2); read.mesh.num_boundary_edges()]
        );
        assert!(
            read.warnings
                .iter()
                .all(|w| !w.contains("line element") && !w.contains("several physical groups")),
            "{:?}",
            read.warnings
        );
    }
    assert_eq!(bits(a.mesh.vertices()), bits(b.mesh.vertices()));
    assert_eq!(a.mesh.cells(), b.mesh.cells());
    assert_eq!(a.reoriented, b.reoriented);

    let r = msh(GMSH_RECT_PARAMETRIC_41).unwrap();
    assert!(
        r.reoriented.is_empty() && r.warnings.is_empty(),
        "{:?}",
        r.warnings
    );
    assert!((r.mesh.area() - 2.0).abs() < 1e-13);
    assert!((r.mesh.perimeter() - 6.0).abs() < 1e-13);
    // And a Gmsh mesh round-trips through our .vtu exactly.
    let mut w = VtuWriter::new(VtuFormat::Ascii);
    let bytes = w.render(&a.mesh, &[]).unwrap().to_vec();
    let back = read_vtu_bytes(&bytes, Path::new("gmsh.vtu")).unwrap();
    assert_eq!(bits(back.mesh.vertices()), bits(a.mesh.vertices()));
    assert_eq!(back.mesh.cells(), a.mesh.cells());
}

/// Valid files of every kind the readers take, for mutation.
fn sample_files() -> Vec<(bool, Vec<u8>)> {
    let mesh = disk(Point2::origin(), 1.0, 1).unwrap();
    let u: Vec<f64> = mesh.vertices().iter().map(|p| p.x).collect();
    let mut files = Vec::new();
    for format in [VtuFormat::Ascii, VtuFormat::Binary] {
        let mut w = VtuWriter::new(format);
        files.push((
            true,
            w.render(&mesh, &[Field::point_scalar("u", &u)])
                .unwrap()
                .to_vec(),
        ));
    }
    for (raw, compress) in [(true, false), (true, true), (false, false), (false, true)] {
        files.push((true, appended(&mesh, &u, raw, compress)));
    }
    files.push((true, MESHIO_ZLIB.as_bytes().to_vec()));
    files.push((true, VTK_APPENDED_RAW_ZLIB.to_vec()));
    files.push((true, VTK_APPENDED_BASE64.as_bytes().to_vec()));
    for text in [MSH41, MSH22, GMSH_RECT_PARAMETRIC_41, GROUPS_22, GROUPS_41] {
        files.push((false, text.as_bytes().to_vec()));
    }
    files
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]
    /// Truncated, corrupted, spliced files: an error or a valid mesh, never a panic.
    #[test]
    fn readers_never_panic_on_mutated_files(
        which in 0usize..14, // one per sample file
        cut in 0.0f64..1.0,
        edits in prop::collection::vec((0.0f64..1.0, any::<u8>()), 0..4),
        splice in prop::option::of((0.0f64..1.0, 0.0f64..1.0)),
    ) {
        static FILES: std::sync::OnceLock<Vec<(bool, Vec<u8>)>> = std::sync::OnceLock::new();
        let files = FILES.get_or_init(sample_files);
        let (is_vtu, mut bytes) = files[which % files.len()].clone();
        for (at, b) in edits {
            let i = (at * bytes.len() as f64) as usize % bytes.len();
            bytes[i] = b;
        }
        if let Some((a, b)) = splice {
            let (a, b) = ((a * bytes.len() as f64) as usize, (b * bytes.len() as f64) as usize);
            let (a, b) = (a.min(b), a.max(b));
            bytes.drain(a..b);
        }
        bytes.truncate(((cut * 1.2) * bytes.len() as f64) as usize);
        let result = if is_vtu {
            read_vtu_bytes(&bytes, Path::new("mutated.vtu"))
        } else {
            read_msh_str(&String::from_utf8_lossy(&bytes), Path::new("mutated.msh"))
        };
        if let Ok(read) = result {
            prop_assert!(read.mesh.num_cells() > 0);
        }
    }
}

// Files written by VTK 9.7 (`vtk` from PyPI, the library ParaView is built on) from one of ours:
// the r = 2 unit disk with point data u = x and w = (x, y) and cell data area. Appended raw data
// with zlib (ParaView's default, a binary file), appended base64 with UInt64 headers, and inline
// binary with zlib.

const VTK_APPENDED_RAW_ZLIB: &[u8] = include_bytes!("data/vtk_appended_raw_zlib.vtu.bin");
const VTK_APPENDED_BASE64: &str = include_str!("data/vtk_appended_base64.vtu.txt");
const VTK_BINARY_ZLIB: &str = include_str!("data/vtk_binary_zlib.vtu.txt");

#[test]
fn reads_vtk_written_files() {
    // The files were written from the r = 2 disk in the level-by-level numbering of two single
    // refinements (`disk` renumbers vertices for locality since).
    let circle = motile_mesh::Circle::unit();
    let mesh = motile_mesh::disk_coarse(Point2::origin(), 1.0)
        .and_then(|m| m.refined(&circle))
        .and_then(|m| m.refined(&circle))
        .unwrap();
    let u: Vec<f64> = mesh.vertices().iter().map(|p| p.x).collect();
    let w: Vec<Vector2<f64>> = mesh.vertices().iter().map(|p| p.coords).collect();
    let area = mesh.cell_areas();
    for bytes in [
        VTK_APPENDED_RAW_ZLIB,
        VTK_APPENDED_BASE64.as_bytes(),
        VTK_BINARY_ZLIB.as_bytes(),
    ] {
        let read = read_vtu_bytes(bytes, Path::new("vtk.vtu")).unwrap();
        assert_eq!(bits(read.mesh.vertices()), bits(mesh.vertices()));
        assert_eq!(read.mesh.cells(), mesh.cells());
        assert!(read.warnings.is_empty(), "{:?}", read.warnings);
        assert_eq!(fbits(read.point_scalar("u").unwrap()), fbits(&u));
        assert_eq!(read.point_vector("w").unwrap(), w);
        assert_eq!(
            fbits(read.cell_field("area").unwrap().as_scalar().unwrap()),
            fbits(&area)
        );
    }
    // Compressors other than zlib are refused by name.
    let lz4 = VTK_BINARY_ZLIB.replace("vtkZLibDataCompressor", "vtkLZ4DataCompressor");
    let m = parse_message(&read_vtu_bytes(lz4.as_bytes(), Path::new("lz4.vtu")).unwrap_err());
    assert!(
        m.contains("unsupported compressor \"vtkLZ4DataCompressor\""),
        "{m}"
    );
}

#[test]
fn a_gmsh_mesh_that_overlaps_itself_names_the_nodes() {
    // A strip of 19 quadrangles winding twice round the origin between radii 1 and 2.
    let n = 19;
    let mut text = format!("$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n{}\n", 2 * n);
    for k in 0..n {
        let t = 4.0 * std::f64::consts::PI * k as f64 / n as f64;
        for (i, r) in [1.0, 2.0].into_iter().enumerate() {
            let tag = 2 * k + i + 1;
            text += &format!("{tag} {} {} 0\n", r * t.cos(), r * t.sin());
        }
    }
    text += &format!("$EndNodes\n$Elements\n{n}\n");
    for k in 0..n {
        let j = (k + 1) % n;
        let (a, b, c, d) = (2 * k + 1, 2 * k + 2, 2 * j + 2, 2 * j + 1);
        text += &format!("{} 3 2 1 1 {a} {b} {c} {d}\n", k + 1);
    }
    text += "$EndElements\n";
    let err = msh(&text).unwrap_err();
    assert!(
        matches!(&err, MeshError::InvalidMeshFile { error, .. }
            if matches!(**error, MeshError::BoundaryIntersection { .. })),
        "{err}"
    );
    let m = err.to_string();
    assert!(m.contains("boundary edges from node "), "{m}");
    assert!(m.contains("the boundary meets itself"), "{m}");
}

/// A mesh error of a file names the place in the file's terms: the nodes and elements of a
/// non-manifold edge, the node of a non-manifold vertex or of a non-finite coordinate.
#[test]
fn gmsh_mesh_errors_name_nodes_and_elements() {
    let file = |nodes: &[(u64, f64, f64)], quads: &[[u64; 4]]| {
        let mut t = format!(
            "$MeshFormat\n2.2 0 8\n$EndMeshFormat\n$Nodes\n{}\n",
            nodes.len()
        );
        for (n, x, y) in nodes {
            t += &format!("{n} {x} {y} 0\n");
        }
        t += &format!("$EndNodes\n$Elements\n{}\n", quads.len());
        for (k, q) in quads.iter().enumerate() {
            t += &format!("{} 3 2 1 1 {} {} {} {}\n", k + 1, q[0], q[1], q[2], q[3]);
        }
        t + "$EndElements\n"
    };
    let square = [(1, 0.0, 0.0), (2, 1.0, 0.0), (3, 1.0, 1.0), (4, 0.0, 1.0)];
    // Two squares meeting at node 3 only.
    let bowtie = file(
        &[
            square,
            [(5, 2.0, 1.0), (6, 2.0, 2.0), (7, 1.0, 2.0), (8, 9.0, 9.0)],
        ]
        .concat(),
        &[[1, 2, 3, 4], [3, 5, 6, 7]],
    );
    // Three cells on the edge from node 2 to node 3.
    let fin = file(
        &[
            square,
            [(8, 2.0, 0.0), (9, 2.0, 1.0), (10, 3.0, 0.0), (11, 3.0, 1.0)],
        ]
        .concat(),
        &[[1, 2, 3, 4], [2, 8, 9, 3], [2, 10, 11, 3]],
    );
    let nan = file(
        &[
            (1, 0.0, 0.0),
            (2, f64::NAN, 0.0),
            (3, 1.0, 1.0),
            (4, 0.0, 1.0),
        ],
        &[[1, 2, 3, 4]],
    );
    for (text, place) in [
        (bowtie, "node 3"),
        (
            fin,
            "edge from node 2 to node 3 in element 1 (line 17), element 2 (line 18), element 3 \
             (line 19)",
        ),
        (nan, "node 2"),
    ] {
        let err = msh(&text).unwrap_err();
        assert_eq!(invalid(&err).0, place, "{err}");
    }
}
