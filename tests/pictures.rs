//! Pictures and exports: exports read back, crack pixels where the bonds are.

use std::path::PathBuf;
use std::process::Command;

use brittle::engine::{INTACT, PREBROKEN};
use brittle::outputs::crackmap::{render_rgb, ColorBy, CrackMapOptions};
use brittle::{RunConfig, Sample};

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("brittle-pic-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn sample(overrides: &[&str]) -> Sample {
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Sample::build(&RunConfig::from_json_with_overrides(None, &o).unwrap()).unwrap()
}

/// Break steps from a run's bonds.csv (INTACT / PREBROKEN encoding).
fn break_steps(dir: &std::path::Path) -> Vec<u32> {
    std::fs::read_to_string(dir.join("bonds.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            match (c[5], c[6]) {
                ("1", _) => PREBROKEN,
                (_, "") => INTACT,
                (_, s) => s.parse().unwrap(),
            }
        })
        .collect()
}

#[test]
fn exports_read_back_with_counts_fields_and_known_values() {
    let out = tmp("exports");
    let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args(["run", "--out", out.to_str().unwrap()])
        .args([
            "--set",
            "lattice.nx=30",
            "--set",
            "lattice.ny=30",
            "--set",
            "run.steps=600",
            "--set",
            "impact.f_max=0.75",
        ])
        .args([
            "--set",
            "microstructure.microcracks.count=20",
            "--frames",
            "300,600",
            "--export",
            "xyz,vtk,dump",
        ])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s = sample(&["lattice.nx=30", "lattice.ny=30"]);
    let (n, nb) = (s.lattice.n_particles(), s.lattice.n_bonds());
    let bs = break_steps(&out);
    let broken_at = |step: u32| bs.iter().filter(|&&b| b != INTACT && b <= step).count();
    assert!(broken_at(600) > 20, "the impact breaks bonds");

    // Extended XYZ: two frames of n particles; broken bonds per particle add up to twice the
    // broken bonds; particle 1 sits at its site plus its displacement.
    let xyz = std::fs::read_to_string(out.join("trajectory.xyz")).unwrap();
    let lines: Vec<&str> = xyz.lines().collect();
    assert_eq!(lines.len(), 2 * (n + 2));
    for (f, step) in [(0usize, 300u32), (1, 600)] {
        let head = &lines[f * (n + 2)..];
        assert_eq!(head[0], n.to_string());
        assert!(
            head[1].contains("Properties=species:S:1:pos:R:3:velo:R:3")
                && head[1].contains(&format!("step={step}"))
        );
        let rows: Vec<Vec<f64>> = head[2..n + 2]
            .iter()
            .map(|l| l.split(' ').skip(1).map(|x| x.parse().unwrap()).collect())
            .collect();
        // pos 0-2, velo 3-5, masses 6, momenta 7-9, id 10, radius 11, displacement 12-14,
        // broken_bonds 15, grain 16.
        let total: f64 = rows.iter().map(|r| r[15]).sum();
        assert_eq!(total as usize, 2 * broken_at(step), "frame {step}");
        let site = s.lattice.site(0);
        assert!((rows[0][0] - (site[0] * 1e6 + rows[0][12])).abs() < 1e-5);
        assert!((rows[0][1] - (site[1] * 1e6 + rows[0][13])).abs() < 1e-5);
        assert!(
            rows.iter().any(|r| r[4] != 0.0),
            "the pulse moves particles"
        );
    }

    // LAMMPS dump: two frames, each with its atom count and 15 columns per atom.
    let dump = std::fs::read_to_string(out.join("trajectory.dump")).unwrap();
    assert_eq!(dump.matches("ITEM: NUMBER OF ATOMS").count(), 2);
    assert_eq!(
        dump.lines().filter(|l| l.split(' ').count() == 15).count(),
        2 * n
    );

    // VTK XML: points, line cells then vertex cells, and the break step of every bond at
    // the frame; the collection lists both frames.
    let array = |vtu: &str, name: &str| -> Vec<i64> {
        let head = vtu.find(&format!("Name=\"{name}\"")).unwrap();
        let body = &vtu[head + vtu[head..].find('>').unwrap() + 1..];
        body[..body.find("</DataArray>").unwrap()]
            .split_whitespace()
            .map(|v| v.parse().unwrap())
            .collect()
    };
    let vtu = std::fs::read_to_string(out.join("vtk/frame_000600.vtu")).unwrap();
    assert!(vtu.contains(&format!(
        "<Piece NumberOfPoints=\"{n}\" NumberOfCells=\"{}\">",
        nb + n
    )));
    let types = array(&vtu, "types");
    assert!(types[..nb].iter().all(|&t| t == 3) && types[nb..].iter().all(|&t| t == 1));
    let steps = array(&vtu, "break_step");
    for (b, &v) in bs.iter().enumerate() {
        let want = match v {
            INTACT => -1,
            PREBROKEN => 0,
            s => s as i64,
        };
        assert_eq!(steps[b], want, "bond {b}");
    }
    let vtu300 = std::fs::read_to_string(out.join("vtk/frame_000300.vtu")).unwrap();
    let broken: i64 = array(&vtu300, "broken").iter().sum();
    assert_eq!(broken as usize, broken_at(300));
    let pvd = std::fs::read_to_string(out.join("vtk/run.pvd")).unwrap();
    assert!(pvd.contains("file=\"frame_000300.vtu\"") && pvd.contains("file=\"frame_000600.vtu\""));
    assert!(!out.join("vtk/frame_000600.vtk").exists(), "no legacy VTK");
}

fn is_crack(p: &[u8]) -> bool {
    p == [200, 20, 30]
}

#[test]
fn crack_pixels_lie_on_the_broken_bond_and_an_intact_sample_has_none() {
    let s = sample(&["lattice.nx=20", "lattice.ny=20"]);
    let opts = CrackMapOptions {
        up_to_step: 100,
        title: "t".into(),
        pixels_per_spacing: 10.0,
        color_by: ColorBy::Class,
    };
    let intact = vec![INTACT; s.lattice.n_bonds()];
    let (w, _, img) = render_rgb(&s, &intact, &opts).unwrap();
    assert!(
        !img.chunks(3).any(is_crack),
        "an intact sample has crack pixels"
    );
    // Break two bonds far apart and find their pixels.
    let pick = |i: usize, j: usize| {
        let p = (j * s.lattice.nx + i) as u32;
        s.lattice
            .bonds
            .iter()
            .position(|b| b.p == p && b.orientation == brittle::lattice::Orientation::Deg0)
            .unwrap()
    };
    let (b1, b2) = (pick(3, 3), pick(14, 7));
    let render = |broken: &[usize]| {
        let mut bs = intact.clone();
        for &b in broken {
            bs[b] = 50;
        }
        let (_, _, img) = render_rgb(&s, &bs, &opts).unwrap();
        img.chunks(3).map(is_crack).collect::<Vec<bool>>()
    };
    let (only1, only2, both) = (render(&[b1]), render(&[b2]), render(&[b1, b2]));
    // A bond's own pixels: crack-coloured with it, not without it (the legend's sample line
    // is in every picture with a crack, so it cancels).
    let centre = |with: &[bool], without: &[bool]| {
        let px: Vec<(f64, f64)> = (0..with.len())
            .filter(|&k| with[k] && !without[k])
            .map(|k| ((k as u32 % w) as f64, (k as u32 / w) as f64))
            .collect();
        assert!(px.len() >= 5, "a broken bond is drawn with visible pixels");
        let n = px.len() as f64;
        (
            px.iter().map(|p| p.0).sum::<f64>() / n,
            px.iter().map(|p| p.1).sum::<f64>() / n,
        )
    };
    let (c1, c2) = (centre(&both, &only2), centre(&both, &only1));
    let mid = |b: usize| {
        let bond = s.lattice.bonds[b];
        let (p, q) = (
            s.lattice.site(bond.p as usize),
            s.lattice.site(bond.q as usize),
        );
        (
            (p[0] + q[0]) / 2.0 / s.lattice.spacing,
            (p[1] + q[1]) / 2.0 / s.lattice.spacing,
        )
    };
    let (m1, m2) = (mid(b1), mid(b2));
    eprintln!(
        "pixel offset ({}, {}), expected ({}, {})",
        c2.0 - c1.0,
        c2.1 - c1.1,
        (m2.0 - m1.0) * 10.0,
        (m2.1 - m1.1) * 10.0
    );
    let px = 10.0;
    assert!(
        ((c2.0 - c1.0) - (m2.0 - m1.0) * px).abs() < 3.0,
        "x offset {} vs {}",
        c2.0 - c1.0,
        (m2.0 - m1.0) * px
    );
    assert!(
        ((c2.1 - c1.1) - (m2.1 - m1.1) * px).abs() < 3.0,
        "y offset {} vs {}",
        c2.1 - c1.1,
        (m2.1 - m1.1) * px
    );
    // A bond broken after the map's step is not drawn.
    let mut bs = intact.clone();
    bs[b1] = 50;
    bs[b2] = 500;
    let (_, _, img) = render_rgb(&s, &bs, &opts).unwrap();
    assert_eq!(img.chunks(3).map(is_crack).collect::<Vec<_>>(), only1);
}

#[test]
fn pictures_are_deterministic() {
    let (a, b) = (tmp("det-a"), tmp("det-b"));
    for d in [&a, &b] {
        let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
            .args([
                "run",
                "--out",
                d.to_str().unwrap(),
                "--set",
                "lattice.nx=30",
                "--set",
                "lattice.ny=30",
            ])
            .args([
                "--set",
                "run.steps=500",
                "--set",
                "impact.f_max=0.75",
                "--frames",
                "250,500",
                "--fields",
                "speed,syy",
            ])
            .args(["--gif", "--color-by", "step"])
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    }
    for f in [
        "crack.png",
        "crack_panel.png",
        "crack_steps.png",
        "crack.gif",
        "fields/speed_000250.png",
        "fields/syy_000500.png",
        "frames/crack_000500.png",
        "crack.svg",
        "crack_panel.svg",
        "fields/syy_000500.svg",
    ] {
        assert_eq!(
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
            "{f} differs"
        );
    }
}

// ---- SVG beside every PNG, labelled colour bars, tidy ticks, clear scale bar, legends.

/// Checks that `svg` is well-formed XML (balanced tags, quoted attributes) with an `<svg`
/// root, and returns the text of its `<text>` elements (entities decoded).
fn svg_texts(svg: &str, what: &str) -> Vec<String> {
    let mut rest = svg.trim_start();
    if rest.starts_with("<?xml") {
        rest = &rest[rest.find("?>").expect("prolog ends") + 2..];
    }
    assert!(
        rest.trim_start().starts_with("<svg"),
        "{what}: root is not <svg"
    );
    let mut stack: Vec<String> = Vec::new();
    let mut texts = Vec::new();
    let mut roots = 0;
    let b = rest.as_bytes();
    let mut i = 0;
    let mut text_start = None;
    while i < b.len() {
        if b[i] != b'<' {
            i += 1;
            continue;
        }
        if rest[i..].starts_with("<!--") {
            i += rest[i..].find("-->").expect("comment ends") + 3;
            continue;
        }
        // The tag's end: the first '>' outside quotes.
        let mut j = i + 1;
        let mut quote = None;
        while j < b.len() {
            match (quote, b[j]) {
                (None, b'"') | (None, b'\'') => quote = Some(b[j]),
                (Some(q), c) if c == q => quote = None,
                (None, b'>') => break,
                _ => {}
            }
            j += 1;
        }
        assert!(j < b.len(), "{what}: tag at {i} never closes");
        let tag = &rest[i + 1..j];
        if let Some(name) = tag.strip_prefix('/') {
            let open = stack
                .pop()
                .unwrap_or_else(|| panic!("{what}: stray </{name}>"));
            assert_eq!(open, name.trim(), "{what}: </{name}> closes <{open}>");
            if open == "text" {
                let raw = &rest[text_start.take().unwrap()..i];
                texts.push(
                    raw.replace("&lt;", "<")
                        .replace("&gt;", ">")
                        .replace("&quot;", "\"")
                        .replace("&apos;", "'")
                        .replace("&amp;", "&")
                        .trim()
                        .to_string(),
                );
            }
        } else {
            let name: String = tag
                .chars()
                .take_while(|c| !c.is_whitespace() && *c != '/')
                .collect();
            assert!(!name.is_empty(), "{what}: empty tag at {i}");
            if stack.is_empty() {
                roots += 1;
                assert_eq!(name, "svg", "{what}: root element");
            }
            if !tag.ends_with('/') {
                if name == "text" {
                    text_start = Some(j + 1);
                }
                stack.push(name);
            }
        }
        i = j + 1;
    }
    assert!(stack.is_empty(), "{what}: unclosed {stack:?}");
    assert_eq!(roots, 1, "{what}: one root element");
    texts
}

fn read_svg(p: &std::path::Path) -> Vec<String> {
    let s = std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()));
    svg_texts(&s, &p.display().to_string())
}

/// Number labels are tidy: no exponent, and a whole number is written with decimals only
/// where another label of the picture needs that many (consistent precision, as in
/// `0.5, 1.0, 1.5`), never `1400.0` on an axis of whole numbers.
fn assert_tidy_numbers(texts: &[String], what: &str) {
    let nums: Vec<(&str, f64)> = texts
        .iter()
        .map(|t| t.trim())
        .filter_map(|t| t.parse::<f64>().ok().map(|v| (t, v)))
        .collect();
    assert!(!nums.is_empty(), "{what}: no tick labels");
    let decimals = |t: &str| t.split_once('.').map_or(0, |(_, d)| d.len());
    for &(t, v) in &nums {
        assert!(
            !t.contains(['e', 'E']),
            "{what}: tick {t:?} in exponent form"
        );
        let d = decimals(t);
        if d > 0 && v.fract() == 0.0 {
            assert!(
                nums.iter()
                    .any(|&(u, w)| decimals(u) == d && w.fract() != 0.0),
                "{what}: whole tick {t:?} written with decimals no other tick needs"
            );
        }
    }
}

fn run_brittle(out: &std::path::Path, args: &[&str]) {
    let o = Command::new(env!("CARGO_BIN_EXE_brittle"))
        .args(["run", "--out", out.to_str().unwrap()])
        .args(args)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

fn pngs_under(d: &std::path::Path, out: &mut Vec<PathBuf>) {
    for e in std::fs::read_dir(d).unwrap().flatten() {
        let p = e.path();
        if p.is_dir() {
            pngs_under(&p, out);
        } else if p.extension().is_some_and(|x| x == "png") {
            out.push(p);
        }
    }
}

#[test]
fn every_png_has_an_svg_with_labelled_colour_bars_and_tidy_ticks() {
    let out = tmp("svg");
    run_brittle(
        &out,
        &[
            "--set",
            "lattice.nx=30",
            "--set",
            "lattice.ny=30",
            "--set",
            "run.steps=500",
            "--set",
            "impact.f_max=0.75",
            "--frames",
            "250,500",
            "--fields",
            "speed,energy,syy",
            "--color-by",
            "step",
        ],
    );
    let mut pngs = Vec::new();
    pngs_under(&out, &mut pngs);
    for want in [
        "crack.png",
        "crack_panel.png",
        "crack_steps.png",
        "frames/crack_000250.png",
        "fields/speed_000500.png",
    ] {
        assert!(pngs.contains(&out.join(want)), "{want} missing");
    }
    for png in &pngs {
        let svg = png.with_extension("svg");
        assert!(svg.exists(), "no SVG beside {}", png.display());
        let texts = read_svg(&svg);
        assert_tidy_numbers(&texts, &svg.display().to_string());
    }
    // No temporary file left behind (the SVGs are written atomically like the PNGs).
    for d in [out.clone(), out.join("fields"), out.join("frames")] {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let n = e.file_name().to_string_lossy().to_string();
            assert!(!n.ends_with(".partial"), "{n} left in {}", d.display());
        }
    }
    // Colour bars name the quantity and its unit.
    let speed = read_svg(&out.join("fields/speed_000500.svg"));
    assert!(speed.iter().any(|t| t == "speed (m/s)"), "{speed:?}");
    let energy = read_svg(&out.join("fields/energy_000500.svg"));
    assert!(
        energy
            .iter()
            .any(|t| t.starts_with("energy (") && t.ends_with("J)")),
        "{energy:?}"
    );
    let syy = read_svg(&out.join("fields/syy_000500.svg"));
    assert!(
        syy.iter()
            .any(|t| t.starts_with("σyy (") && t.ends_with("Pa)")),
        "{syy:?}"
    );
    // The crack map's axis reads whole micrometres: 0, 200, ..., no "200.0".
    let crack = read_svg(&out.join("crack.svg"));
    assert!(crack.iter().any(|t| t == "200"), "{crack:?}");
    assert!(!crack.iter().any(|t| t.ends_with(".0")), "{crack:?}");
    assert!(crack.iter().any(|t| t == "100 µm"), "scale bar label");
}

#[test]
fn tick_labels_are_plain_with_one_precision_per_axis() {
    use brittle::outputs::canvas::{tick_decimals, tick_label};
    assert_eq!(tick_decimals(0.0, 1400.0, 10), 0);
    assert_eq!(tick_label(1400.0, tick_decimals(0.0, 1400.0, 10)), "1400");
    let d = tick_decimals(0.2, 0.8, 10);
    assert!(d >= 1);
    assert_eq!(tick_label(0.25, 2), "0.25");
    assert_eq!(tick_label(-0.0, 1), "0.0");
    assert!(!tick_label(30.0, tick_decimals(0.0, 35.0, 10)).contains('e'));
    assert_eq!(tick_label(30.0, tick_decimals(0.0, 35.0, 10)), "30");
}

/// A pixel of a particle: saturated colour (text and axes are grey or black).
fn saturated(p: &[u8]) -> bool {
    let (mx, mn) = (*p.iter().max().unwrap(), *p.iter().min().unwrap());
    mx - mn > 60
}

#[test]
fn a_50x_magnified_sample_stays_inside_the_plot_area() {
    let out = tmp("magnified");
    run_brittle(
        &out,
        &[
            "--set",
            "lattice.nx=30",
            "--set",
            "lattice.ny=30",
            "--set",
            "run.steps=3000",
            "--set",
            "impact.f_max=0.75",
            "--frames",
            "3000",
            "--fields",
            "speed",
            "--magnify",
            "50",
        ],
    );
    let img = image::open(out.join("fields/speed_003000.png"))
        .unwrap()
        .to_rgb8();
    let (w, h) = img.dimensions();
    // The plot area's bottom edge: the lowest row that is black over most of its width
    // (the x axis), left of the colour bar.
    let plot_right = w - 150;
    let black = |x: u32, y: u32| img.get_pixel(x, y).0.iter().all(|&c| c < 60);
    let axis = (0..h)
        .rev()
        .find(|&y| (0..plot_right).filter(|&x| black(x, y)).count() as u32 > plot_right / 2)
        .expect("an x axis");
    let left = (0..plot_right)
        .find(|&x| (0..axis).filter(|&y| black(x, y)).count() as u32 > axis / 2)
        .expect("a y axis");
    // No particle pixel within 2 px of the plot's bottom or left edge: nothing clipped.
    for y in axis.saturating_sub(2)..h {
        for x in 0..plot_right {
            assert!(
                !saturated(&img.get_pixel(x, y).0),
                "particle pixel at ({x}, {y}), axis row {axis}"
            );
        }
    }
    for y in 0..axis {
        for x in left..left + 3 {
            assert!(
                !saturated(&img.get_pixel(x, y).0),
                "particle at the left edge"
            );
        }
    }
    // The displaced sample needs more room than the undeformed one: the 50x picture is
    // taller than the 1x picture of the same frame.
    let plain = tmp("magnified-1");
    run_brittle(
        &plain,
        &[
            "--set",
            "lattice.nx=30",
            "--set",
            "lattice.ny=30",
            "--set",
            "run.steps=3000",
            "--set",
            "impact.f_max=0.75",
            "--frames",
            "3000",
            "--fields",
            "speed",
            "--magnify",
            "1",
        ],
    );
    let one = image::open(plain.join("fields/speed_003000.png"))
        .unwrap()
        .to_rgb8();
    assert!(
        img.height() > one.height(),
        "the 50x picture's plot range grows to hold the displaced sample"
    );
}

#[test]
fn the_scale_bar_sits_below_every_bond() {
    let s = sample(&["lattice.nx=40", "lattice.ny=20"]);
    let opts = CrackMapOptions {
        up_to_step: 100,
        title: "t".into(),
        pixels_per_spacing: 10.0,
        color_by: ColorBy::Class,
    };
    // Every bond broken: the crack colour covers the whole sample.
    let all = vec![50; s.lattice.n_bonds()];
    let (w, h, img) = render_rgb(&s, &all, &opts).unwrap();
    let px = |x: u32, y: u32| &img[((y * w + x) * 3) as usize..((y * w + x) * 3 + 3) as usize];
    let lowest_crack = (0..h)
        .rev()
        .find(|&y| (0..w / 2).any(|x| is_crack(px(x, y))))
        .unwrap();
    // The scale bar: a black horizontal run about 100 um (10 px per 10 um) long.
    let bar_len = 100.0;
    let bar_row = (0..h)
        .find(|&y| {
            let mut run = 0;
            let mut best = 0;
            for x in 0..w {
                if px(x, y).iter().all(|&c| c < 40) {
                    run += 1;
                    best = best.max(run);
                } else {
                    run = 0;
                }
            }
            (best as f64 - bar_len).abs() <= 6.0
        })
        .expect("a scale bar");
    assert!(
        bar_row > lowest_crack + 3,
        "scale bar row {bar_row} is not below the lowest crack pixel {lowest_crack}"
    );
}

#[test]
fn study_legends_name_only_the_settings_that_vary() {
    use brittle::experiments::runner::{run_study, StudyOptions};
    use brittle::experiments::study::Study;
    let study = Study::from_json(
        r#"{
  "name": "legends",
  "base": {"lattice": {"nx": 16, "ny": 16}, "run": {"steps": 200, "observe_every": 20}},
  "grid": {"impact.f_max": [0.5, 0.75], "microstructure.microcracks.fraction": [0.0, 0.03]},
  "seeds": 1,
  "seed": 7
}"#,
    )
    .unwrap();
    let out = tmp("legends");
    run_study(&study, &out, &StudyOptions::cpu(2, None)).unwrap();
    let plots = out.join("plots");
    let vs_f = read_svg(&plots.join("n_d_vs_impact_f_max.svg"));
    // Each line with the runs behind its points.
    for want in ["0 % (n = 1)", "3 % (n = 1)"] {
        assert!(vs_f.iter().any(|t| t == want), "{want:?} not in {vs_f:?}");
    }
    let vs_c = read_svg(&plots.join("n_d_vs_microstructure_microcracks_fraction.svg"));
    for want in ["F_max = 0.5 N (n = 1)", "F_max = 0.75 N (n = 1)"] {
        assert!(vs_c.iter().any(|t| t == want), "{want:?} not in {vs_c:?}");
    }
    let curves = read_svg(&plots.join("n_d_vs_time.svg"));
    assert!(
        curves.iter().any(|t| t == "F_max = 0.5 N, 3 % (n = 1)"),
        "{curves:?}"
    );
    for t in vs_f.iter().chain(&vs_c).chain(&curves) {
        assert!(
            !t.contains("f_max=") && !t.contains("fraction="),
            "dotted key in a legend: {t:?}"
        );
        // Titles name the key in words too.
        assert!(
            !t.contains("impact.") && !t.contains("microstructure."),
            "{t:?}"
        );
    }
    assert!(
        vs_f.iter().any(|t| t.ends_with("vs pulse height F_max")),
        "{vs_f:?}"
    );
    // The same plots as PNG, still.
    assert!(plots.join("n_d_vs_time.png").exists());
}
