//! `arm plan --view` and `arm run --view` as users run them: the page in a real browser
//! (headless Chromium: it loads, reports its frames and objects, puts the tool where `arm fk`
//! puts it at the time the slider is moved to, draws the scene, logs no error), and the
//! command line's checks of the file named.
//!
//! The browser tests skip (with a message) where no Chromium is found, unless
//! `ARMSCRIPT_REQUIRE_CHROMIUM` is set, as `.ci/run` does; `ARMSCRIPT_CHROMIUM` names the
//! browser to use. `ARMSCRIPT_VIEW_SCREENSHOT=docs/view-lab5.png` keeps the lab task's
//! screenshot there (the README's picture).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use armscript::robot::Robot;

use crate::common::{arm, code, json};

/// The page may not grow past this for the lab task (the bound).
const MAX_PAGE_BYTES: u64 = 3_000_000;

/// A fresh folder of this test's own.
fn temp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armscript-view-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("a temporary folder");
    dir
}

/// The browser: `ARMSCRIPT_CHROMIUM`, or the first of the usual names on `PATH`.
fn chromium() -> Option<PathBuf> {
    if let Some(named) = std::env::var_os("ARMSCRIPT_CHROMIUM") {
        return Some(PathBuf::from(named));
    }
    let path = std::env::var_os("PATH")?;
    ["chromium", "chromium-browser", "google-chrome"]
        .iter()
        .flat_map(|name| std::env::split_paths(&path).map(move |dir| dir.join(name)))
        .find(|candidate| candidate.is_file())
}

/// The browser, or `None` after saying why the test is skipped (a failure where CI requires
/// the browser).
fn browser_or_skip() -> Option<PathBuf> {
    let found = chromium();
    if found.is_none() {
        assert!(
            std::env::var_os("ARMSCRIPT_REQUIRE_CHROMIUM").is_none(),
            "Chromium is required here (ARMSCRIPT_REQUIRE_CHROMIUM is set) but none was found"
        );
        eprintln!(
            "skipped: no Chromium found (chromium, chromium-browser, google-chrome or \
             ARMSCRIPT_CHROMIUM; .ci/run installs it)"
        );
    }
    found
}

/// What the page said, after it loaded in the browser.
struct Loaded {
    /// The `data-` attributes of `<body>`, by name (`data-first-frame-ms` as `first-frame-ms`).
    body: HashMap<String, String>,
    /// The browser's log: console messages of the page among it.
    log: String,
}

impl Loaded {
    fn get(&self, name: &str) -> &str {
        self.body.get(name).map_or("", String::as_str)
    }

    fn number(&self, name: &str) -> f64 {
        self.get(name)
            .parse()
            .unwrap_or_else(|_| panic!("data-{name} is not a number: {:?}", self.body))
    }

    fn numbers(&self, name: &str) -> Vec<f64> {
        (self.get(name).split(','))
            .map(|v| v.parse().expect("a number"))
            .collect()
    }
}

/// Opens `page` at `#t=SECONDS` in headless Chromium; with `screenshot`, saves what it shows.
fn open(browser: &Path, page: &Path, seconds: f64, screenshot: Option<&Path>) -> Loaded {
    let profile = page.with_extension("profile");
    let mut command = Command::new(browser);
    command.args([
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        // WebGL on the CPU: the same pictures with no graphics card.
        "--use-angle=swiftshader",
        "--enable-unsafe-swiftshader",
        "--enable-logging=stderr",
        "--v=0",
        "--no-first-run",
        "--hide-scrollbars",
        "--window-size=1280,800",
        "--virtual-time-budget=2000",
        "--dump-dom",
    ]);
    command.arg(format!("--user-data-dir={}", profile.display()));
    if let Some(png) = screenshot {
        command.arg(format!("--screenshot={}", png.display()));
    }
    command.arg(format!("file://{}#t={seconds}", page.display()));
    // To files, not pipes: the dumped page is larger than a pipe holds while it is waited for.
    let (dom_file, log_file) = (page.with_extension("dom"), page.with_extension("log"));
    let child = command
        .stdout(std::fs::File::create(&dom_file).expect("a DOM file"))
        .stderr(std::fs::File::create(&log_file).expect("a log file"))
        .spawn()
        .expect("chromium starts");
    wait_at_most(child, Duration::from_secs(90));
    let dom = std::fs::read_to_string(&dom_file).expect("the DOM");
    let log = std::fs::read_to_string(&log_file).expect("the log");
    let body = body_data(&dom).unwrap_or_else(|| panic!("no <body> in the page:\n{dom}\n{log}"));
    Loaded { body, log }
}

/// Waits for the child; a failure if it runs longer than `limit` (it is killed).
fn wait_at_most(mut child: std::process::Child, limit: Duration) {
    let started = Instant::now();
    while child.try_wait().expect("chromium runs").is_none() {
        if started.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("chromium did not finish within {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    }
}

/// The `data-` attributes of the dumped DOM's `<body>`.
fn body_data(dom: &str) -> Option<HashMap<String, String>> {
    // The element itself, not a comment that names it.
    let start = dom.find("<body ")?;
    let tag = &dom[start..start + dom[start..].find('>')?];
    let mut found = HashMap::new();
    let mut rest = tag;
    while let Some(at) = rest.find(" data-") {
        rest = &rest[at + 6..];
        let eq = rest.find("=\"")?;
        let name = rest[..eq].to_string();
        rest = &rest[eq + 2..];
        let end = rest.find('"')?;
        let value = (rest[..end].replace("&quot;", "\"").replace("&lt;", "<"))
            .replace("&gt;", ">")
            .replace("&amp;", "&");
        found.insert(name, value);
        rest = &rest[end + 1..];
    }
    Some(found)
}

/// Console messages of the page that are errors: uncaught exceptions, modules that failed.
fn console_errors(log: &str) -> Vec<&str> {
    (log.lines())
        .filter(|l| l.contains(":CONSOLE"))
        .filter(|l| {
            ["Uncaught", "Error", "Failed to", "error"]
                .iter()
                .any(|e| l.contains(e))
        })
        .collect()
}

/// Frames of a plan `duration` long at 50 Hz: every 20 ms, and the end when it is off that grid.
fn frames_of(duration: f64) -> usize {
    let steps = (duration * 50.0 + 1e-9).floor();
    let end_off_grid = duration - steps / 50.0 >= 1e-6;
    steps as usize + 1 + usize::from(end_off_grid)
}

/// The row of a CSV at time `t` (first column), as numbers by column name.
fn row_at(csv: &Path, t: f64) -> HashMap<String, f64> {
    let text = std::fs::read_to_string(csv).expect("the CSV");
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().expect("a header").split(',').collect();
    let row = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect::<Vec<f64>>()
        })
        .find(|cells| (cells[0] - t).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no row at t = {t} in {}", csv.display()));
    header.into_iter().map(String::from).zip(row).collect()
}

/// The tool position `arm fk` gives for joints in degrees.
fn fk_position(joints: &[f64]) -> [f64; 3] {
    let args: Vec<String> = joints.iter().map(|q| format!("{q}")).collect();
    let mut all = vec!["fk"];
    all.extend(args.iter().map(String::as_str));
    all.push("--json");
    let v = json(&arm(&all));
    let p = &v["position_mm"];
    [0, 1, 2].map(|i| p[i].as_f64().expect("a coordinate"))
}

/// Distance between the page's tool point and a position, mm.
fn tool_off(page: &Loaded, expected: [f64; 3]) -> f64 {
    let shown = page.numbers("tool");
    assert_eq!(shown.len(), 3, "{:?}", page.body);
    (0..3)
        .map(|i| (shown[i] - expected[i]).powi(2))
        .sum::<f64>()
        .sqrt()
}

/// The height of a block's bottom as the page places it, from `data-block-positions`.
fn block_bottom(page: &Loaded, name: &str) -> f64 {
    let positions = page.get("block-positions");
    let entry = (positions.split("; "))
        .find(|e| e.starts_with(&format!("{name} ")))
        .unwrap_or_else(|| panic!("{name} not in {positions}"));
    entry
        .split(' ')
        .nth(3)
        .and_then(|z| z.parse().ok())
        .expect("its z")
}

/// Whether a screenshot shows a scene: many colours, and most of it not the background.
fn assert_shows_a_scene(png: &Path) {
    let decoder = png::Decoder::new(std::io::BufReader::new(
        std::fs::File::open(png).expect("the screenshot"),
    ));
    let mut reader = decoder.read_info().expect("a PNG");
    let mut pixels = vec![0; reader.output_buffer_size().expect("a size")];
    let info = reader.next_frame(&mut pixels).expect("its pixels");
    let channels = info.color_type.samples();
    assert!(channels >= 3, "{:?}", info.color_type);
    let rgb: Vec<[u8; 3]> = (pixels[..info.buffer_size()].chunks(channels))
        .map(|p| [p[0], p[1], p[2]])
        .collect();
    let colours: std::collections::HashSet<[u8; 3]> = rgb.iter().copied().collect();
    // The page's background, #eef1f4.
    let background = rgb.iter().filter(|p| **p == [0xee, 0xf1, 0xf4]).count();
    let share = background as f64 / rgb.len() as f64;
    assert!(
        colours.len() > 500,
        "{} colours: a blank picture",
        colours.len()
    );
    assert!(share < 0.6, "{:.0} % background", 100.0 * share);
}

#[test]
fn the_lab_task_s_view_puts_the_tool_where_the_plan_has_it_and_shows_the_scene() {
    let Some(browser) = browser_or_skip() else {
        return;
    };
    let dir = temp("lab5");
    let (page, csv) = (dir.join("lab5.html"), dir.join("lab5.csv"));
    let out = arm(&[
        "plan",
        "scripts/lab5_stack.arm",
        "--view",
        page.to_str().expect("a path"),
        "--csv",
        csv.to_str().expect("a path"),
    ]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::metadata(&page).expect("the page").len();
    assert!(bytes < MAX_PAGE_BYTES, "{bytes} bytes");
    let duration = json(&arm(&["plan", "scripts/lab5_stack.arm", "--json"]))["duration_s"]
        .as_f64()
        .expect("duration_s");
    // Between two frames, while the second block is carried.
    let t = 12.51;
    let png = dir.join("lab5.png");
    let loaded = open(&browser, &page, t, Some(&png));
    let said = format!("{:?}\n{}", loaded.body, loaded.log);
    assert_eq!(loaded.get("ready"), "1", "{said}");
    assert_eq!(loaded.get("errors"), "0", "{said}");
    assert!(console_errors(&loaded.log).is_empty(), "{said}");
    assert_eq!(loaded.get("webgl"), "1", "{said}");
    assert_eq!(
        loaded.number("frames") as usize,
        frames_of(duration),
        "{said}"
    );
    let links = Robot::zju1().collision().links.len();
    assert_eq!(loaded.number("links") as usize, links);
    assert_eq!((loaded.get("blocks"), loaded.get("obstacles")), ("2", "1"));
    assert_eq!(loaded.get("table"), "1");
    assert!((loaded.number("time") - t).abs() < 1e-9, "{said}");
    // The tool where `arm fk` puts the planned joints at that time.
    let row = row_at(&csv, t);
    let joints: Vec<f64> = (1..=6).map(|j| row[&format!("q{j}")]).collect();
    let off = tool_off(&loaded, fk_position(&joints));
    assert!(off < 1.0, "the tool is {off} mm from arm fk's: {said}");
    // The block in the cup hangs from its tip: its top (30 mm up) at the tool.
    assert_eq!(row["suction"], 1.0);
    let held = loaded.get("held").to_string();
    assert!(["b1", "b2"].contains(&held.as_str()), "{said}");
    let top = block_bottom(&loaded, &held) + 30.0;
    let tool_z = loaded.numbers("tool")[2];
    assert!(
        (top - tool_z).abs() <= 5.0,
        "{held} top at {top}, tool at {tool_z}"
    );
    assert_shows_a_scene(&png);
    eprintln!(
        "the lab task's view: {bytes} bytes, first frame {} ms after navigation",
        loaded.get("first-frame-ms")
    );
    assert!(loaded.number("first-frame-ms") < 5000.0, "{said}");
    if let Some(keep) = std::env::var_os("ARMSCRIPT_VIEW_SCREENSHOT") {
        std::fs::copy(&png, &keep).expect("the screenshot kept");
    }
}

#[test]
fn a_run_s_view_shows_what_the_simulator_measured() {
    let Some(browser) = browser_or_skip() else {
        return;
    };
    let dir = temp("run");
    let (page, log) = (dir.join("run.html"), dir.join("run.csv"));
    let out = arm(&[
        "run",
        "scripts/lab5_stack.arm",
        "--fast",
        "--view",
        page.to_str().expect("a path"),
        "--log",
        log.to_str().expect("a path"),
    ]);
    assert_eq!(code(&out), 0, "{}", String::from_utf8_lossy(&out.stderr));
    let t = 20.0;
    let loaded = open(&browser, &page, t, None);
    let said = format!("{:?}\n{}", loaded.body, loaded.log);
    assert_eq!(
        (
            loaded.get("ready"),
            loaded.get("errors"),
            loaded.get("source")
        ),
        ("1", "0", "run"),
        "{said}"
    );
    assert!(console_errors(&loaded.log).is_empty(), "{said}");
    let rows = std::fs::read_to_string(&log)
        .expect("the log")
        .lines()
        .count()
        - 1;
    assert_eq!(
        loaded.number("frames") as usize,
        rows,
        "a frame per setpoint: {said}"
    );
    let row = row_at(&log, t);
    let measured: Vec<f64> = (1..=6).map(|j| row[&format!("q{j}_meas")]).collect();
    let off = tool_off(&loaded, fk_position(&measured));
    assert!(off < 1.0, "the tool is {off} mm from arm fk's: {said}");
}

#[test]
fn the_view_is_an_html_file_of_its_own_that_can_be_written() {
    let dir = temp("names");
    let svg = dir.join("view.svg");
    let out = arm(&[
        "plan",
        "scripts/lab5_stack.arm",
        "--view",
        svg.to_str().expect("a path"),
    ]);
    assert_eq!(code(&out), 2);
    assert!(String::from_utf8_lossy(&out.stderr).contains("name the file `.html`"));
    assert!(!svg.exists());
    let same = dir.join("same.html");
    let same = same.to_str().expect("a path");
    let out = arm(&[
        "plan",
        "scripts/lab5_stack.arm",
        "--view",
        same,
        "--csv",
        same,
    ]);
    assert_eq!(code(&out), 2);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(said.contains("--csv and --view both name"), "{said}");
    // A folder that does not exist: said, with the path.
    let missing = dir.join("no/such/folder/v.html");
    let missing = missing.to_str().expect("a path");
    let plan = ["plan", "scripts/lab5_stack.arm", "--view", missing];
    let run = ["run", "scripts/lab5_stack.arm", "--fast", "--view", missing];
    for args in [&plan[..], &run[..]] {
        let out = arm(args);
        assert_eq!(code(&out), 2, "{args:?}");
        let said = String::from_utf8_lossy(&out.stderr);
        assert!(
            said.contains(&format!(
                "cannot write the view {missing}: its folder does not exist"
            )),
            "{args:?}: {said}"
        );
    }
    // The run stops there: nothing is checked aloud, nothing sent.
    let out = arm(&run);
    assert!(
        out.stdout.is_empty(),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
}

#[test]
fn no_view_is_written_of_a_script_that_has_no_plan() {
    let dir = temp("broken");
    let page = dir.join("broken.html");
    let out = arm(&[
        "plan",
        "tests/bad/limit_pose_target.arm",
        "--view",
        page.to_str().expect("a path"),
    ]);
    assert_eq!(code(&out), 1);
    let said = String::from_utf8_lossy(&out.stderr);
    assert!(
        said.contains("not written: the script has errors"),
        "{said}"
    );
    assert!(!page.exists());
    // A script that fails its dense check still has a plan: its view shows the finding.
    let pond = dir.join("pond.html");
    let out = arm(&[
        "plan",
        "tests/bad/collision_pond.arm",
        "--view",
        pond.to_str().expect("a path"),
    ]);
    assert_eq!(code(&out), 1);
    let html = std::fs::read_to_string(&pond).expect("the page");
    let data = html
        .split("<script type=\"application/json\" id=\"view-data\">")
        .nth(1)
        .and_then(|rest| rest.split("</script>").next())
        .expect("the data");
    let v: serde_json::Value = serde_json::from_str(data).expect("JSON");
    let findings = v["findings"].as_array().expect("findings");
    assert_eq!(findings.len(), 1, "{findings:?}");
    assert_eq!(findings[0]["code"], "arm::collision");
    assert_eq!(findings[0]["part"], "suction cup");
}
