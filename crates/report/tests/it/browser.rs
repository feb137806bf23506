//! The report opened in headless Chromium: no console error, the WebGL view draws, the screenshot
//! is not blank; without WebGL the page says so; a broken page is caught (the checks can fail).

use crate::chromium::{self, console_lines, field, status};
use crate::fixture;
use cellscan_report::{Coloring, Image, RenderParams, Report, Status, Table};
use std::path::{Path, PathBuf};

fn write_report(dir: &Path) -> PathBuf {
    let mut report = Report::new("browser test: painted panel");
    report.add_stage(
        "paint",
        Status::Ok,
        vec![("mean thickness".into(), "21.3 µm".into())],
        Some(Table {
            header: vec!["pass".into(), "length (m)".into()],
            rows: vec![vec!["0".into(), "0.70".into()]],
        }),
    );
    report
        .add_cloud_layer(
            "thickness",
            &fixture::panel(200, 130),
            &Coloring::thickness_um_from_intensities(),
        )
        .unwrap();
    report.add_path_layer("paint path", &fixture::raster());
    report
        .add_render(
            "oblique",
            &RenderParams {
                width: 480,
                height: 360,
                ..RenderParams::default()
            },
        )
        .unwrap();
    let page = dir.join("report.html");
    report.write(&page).unwrap();
    page
}

#[test]
fn report_renders_in_headless_chromium() {
    let Some(browser) = chromium::find("report_renders_in_headless_chromium") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let page = write_report(dir.path());

    let run = chromium::run(&browser, &page, true, &["--dump-dom".to_owned()]);
    assert!(
        console_lines(&run.stderr).is_empty(),
        "console output: {:?}",
        console_lines(&run.stderr)
    );
    let (state, text) =
        status(&run.stdout).unwrap_or_else(|| panic!("no #status in the DOM:\n{}", run.stdout));
    assert_eq!(state, "ok", "{text}");
    let num = |key: &str| -> u64 {
        field(&text, key)
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("no {key} in '{text}'"))
    };
    assert_eq!(num("draws"), 2, "{text}");
    // 26 000 points plus the path's segments.
    assert!(num("primitives") >= 26_000, "{text}");
    assert!(num("pixels") > 20_000, "{text}");
    let rect: Vec<i64> = field(&text, "rect")
        .unwrap()
        .split(',')
        .map(|v| v.parse().unwrap())
        .collect();

    let shot = dir.path().join("shot.png");
    let run = chromium::run(
        &browser,
        &page,
        true,
        &[format!("--screenshot={}", shot.display())],
    );
    assert!(
        console_lines(&run.stderr).is_empty(),
        "console output: {:?}",
        console_lines(&run.stderr)
    );
    let image = Image::from_png(&std::fs::read(&shot).expect("a screenshot was written")).unwrap();
    assert_eq!((image.width, image.height), (1024, 768));
    let mut colors: Vec<[u8; 3]> = image
        .rgb
        .chunks_exact(3)
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    colors.sort_unstable();
    colors.dedup();
    assert!(colors.len() > 200, "{} distinct colors", colors.len());
    // Inside the canvas: saturated (turbo-colored) pixels, not a white or gray box.
    let (x0, y0, w, h) = (rect[0], rect[1], rect[2], rect[3]);
    assert!(w > 500 && h > 300, "{rect:?}");
    let (mut inside, mut colored) = (0usize, 0usize);
    for y in y0.max(0)..(y0 + h).min(768) {
        for x in x0.max(0)..(x0 + w).min(1024) {
            let p = image.get(x, y).unwrap();
            inside += 1;
            let spread = p.iter().max().unwrap() - p.iter().min().unwrap();
            colored += usize::from(spread > 60);
        }
    }
    assert!(
        inside > 0 && colored * 20 > inside,
        "{colored} of {inside} canvas pixels colored"
    );
}

#[test]
fn without_webgl_the_page_says_so() {
    let Some(browser) = chromium::find("without_webgl_the_page_says_so") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let page = write_report(dir.path());
    // `--disable-3d-apis` turns WebGL off whatever the build: Chromium 156.0.8078.159 falls back to
    // software WebGL without the swiftshader flag and logs a deprecation notice on the page's console.
    let args = ["--dump-dom".to_owned(), "--disable-3d-apis".to_owned()];
    let run = chromium::run(&browser, &page, false, &args);
    let (state, text) = status(&run.stdout).expect("a #status in the DOM");
    assert!(
        console_lines(&run.stderr).is_empty(),
        "{:?}",
        console_lines(&run.stderr)
    );
    match state.as_str() {
        "no-webgl" => {
            assert!(
                run.stdout
                    .contains("<div id=\"glmsg\">WebGL is not available"),
                "message shown"
            );
        }
        // A Chromium that still gives software WebGL without the flag.
        "ok" => {
            eprintln!("without_webgl_the_page_says_so: this chromium has WebGL anyway ({text})")
        }
        other => panic!("state {other}: {text}"),
    }
}

#[test]
fn a_script_error_is_caught() {
    let Some(browser) = chromium::find("a_script_error_is_caught") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let page = write_report(dir.path());
    let html = std::fs::read_to_string(&page).unwrap();
    let broken = html.replace("</body>", "<script>notAFunction();</script>\n</body>");
    std::fs::write(&page, broken).unwrap();
    let run = chromium::run(&browser, &page, true, &["--dump-dom".to_owned()]);
    let (state, text) = status(&run.stdout).expect("a #status in the DOM");
    assert_eq!(state, "error", "{text}");
    assert!(text.contains("notAFunction"), "{text}");
    assert!(
        console_lines(&run.stderr)
            .iter()
            .any(|l| l.contains("notAFunction"))
    );
}
