//! Every command that draws with `--plot FILE` (or `ensemble --plot-format`) writes a PDF
//! too: one vector page with the DejaVu fonts embedded, the same drawing as the SVG the
//! same command writes (the PDF is `pdf_from_svg` of that SVG: paths stay paths, text
//! stays text).

use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_kirchhoff");

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("kirchhoff-pdf-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(args: &[&str], dir: &Path) {
    let o = Command::new(BIN)
        .args(args)
        .current_dir(dir)
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// The PDF `pdf` is one page of the SVG `svg`'s size with embedded fonts, and equals the
/// conversion of that SVG.
fn same_drawing(svg: &Path, pdf: &Path) {
    let svg_text = std::fs::read_to_string(svg).unwrap();
    let pdf_bytes = std::fs::read(pdf).unwrap();
    assert!(pdf_bytes.starts_with(b"%PDF-"), "{}", pdf.display());
    let text = String::from_utf8_lossy(&pdf_bytes);
    // PDF 32000-1:2008 §9.9 (embedded font programs) and §7.7.3.3 (the MediaBox)
    assert!(
        text.contains("/FontFile"),
        "{}: no embedded font",
        pdf.display()
    );
    let attr = |name: &str| -> f64 {
        let at = svg_text.find(&format!("{name}=\"")).unwrap() + name.len() + 2;
        svg_text[at..at + svg_text[at..].find('"').unwrap()]
            .parse()
            .unwrap()
    };
    let media = text.split("/MediaBox [").nth(1).expect("a MediaBox");
    let media: Vec<f64> = media[..media.find(']').unwrap()]
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    assert_eq!(
        media,
        [0.0, 0.0, attr("width"), attr("height")],
        "{}",
        pdf.display()
    );
    // the same drawing as the conversion of the SVG: svg2pdf 0.13 numbers a page's
    // resources in the order of a std HashMap (random per process), so two conversions
    // of one SVG differ in object order, not in their objects: equal object counts and
    // equal sizes to within 0.1 % (the numbers' digits)
    let converted = kirchhoff_figures::plot::pdf_from_svg(&svg_text).unwrap();
    let objects = |b: &[u8]| String::from_utf8_lossy(b).matches(" 0 obj").count();
    assert_eq!(
        objects(&converted),
        objects(&pdf_bytes),
        "{}: not the drawing of {}",
        pdf.display(),
        svg.display()
    );
    let (a, b) = (converted.len() as f64, pdf_bytes.len() as f64);
    assert!(
        (a - b).abs() <= 1e-3 * a,
        "{}: {b} bytes, the conversion of {} {a}",
        pdf.display(),
        svg.display()
    );
}

#[test]
fn invariant_plot_pdfs_are_the_svgs_drawn_as_vector_pages() {
    let d = temp("plot");
    for ext in ["svg", "pdf"] {
        let p = format!("p.{ext}");
        run(
            &[
                "pure",
                "--axis",
                "all",
                "--range",
                "-3,3,31",
                "--out",
                &format!("p-{ext}.parquet"),
                "--plot",
                &p,
            ],
            &d,
        );
        let t = format!("t.{ext}");
        run(
            &[
                "trajectory",
                "--figure",
                "tcflipreg",
                "--t-end",
                "20",
                "--samples",
                "401",
            ]
            .into_iter()
            .chain(["--out", &format!("t-{ext}.parquet"), "--plot", &t])
            .collect::<Vec<_>>(),
            &d,
        );
        let s = format!("s.{ext}");
        run(
            &[
                "poincare",
                "--figure",
                "zone7fol:darkgrey",
                "--t-end",
                "200",
                "--plane",
                "l_a=0",
            ]
            .into_iter()
            .chain(["--out", &format!("s-{ext}.parquet"), "--plot", &s])
            .collect::<Vec<_>>(),
            &d,
        );
    }
    for f in ["p", "t", "s"] {
        same_drawing(&d.join(format!("{f}.svg")), &d.join(format!("{f}.pdf")));
    }
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn invariant_ensemble_pdf_is_its_svg_drawn_as_a_vector_page() {
    let d = temp("ensemble");
    std::fs::write(
        d.join("ens.toml"),
        r#"name = "ens"
t_end = 10.0
rtol = 1e-10
samples = 201
[targets]
p_dot_p = 446.3902
energy = 85.6795
l_dot_p = 0.0
[[member]]
label = "dark grey"
p = "0,-?,0"
l = "+?,0,0.02"
[[member]]
label = "family P along -a"
p = "-?,0,0"
l = "0,+?,0"
vary = "l_c"
grid = { linspace = [0.1, 1.1, 3] }
"#,
    )
    .unwrap();
    for ext in ["svg", "pdf"] {
        run(
            &["ensemble", "ens.toml", "--out", ext, "--plot-format", ext],
            &d,
        );
    }
    same_drawing(&d.join("svg/ens.svg"), &d.join("pdf/ens.pdf"));
    let _ = std::fs::remove_dir_all(&d);
}
