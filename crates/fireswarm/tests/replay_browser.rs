//! The replay page in a real browser: headless Chromium (Debian's `chromium`, which
//! `.ci/run` installs and names in `FIRESWARM_CHROMIUM`) opens `fireswarm replay`'s page;
//! the test clicks Play, checks that the map is redrawn, pauses, clicks the slider half-way and
//! checks that the panel shows that step's values (read from `trajectories.csv`, not from the
//! page). The screenshot is kept as `target/tmp/replay-browser.png`. Without
//! `FIRESWARM_CHROMIUM` the test says so and passes.

use std::{
    io::{BufRead, BufReader},
    net::TcpStream,
    path::Path,
    process::{Child, Command, Stdio},
    time::{Duration, Instant},
};

use base64::Engine;
use serde_json::{json, Value};
use tungstenite::{stream::MaybeTlsStream, Message, WebSocket};

/// Kills the browser however the test ends.
struct Browser(Child);

impl Drop for Browser {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// A DevTools connection: numbered commands, events skipped.
struct Cdp {
    ws: WebSocket<MaybeTlsStream<TcpStream>>,
    next: u64,
    session: Option<String>,
}

impl Cdp {
    fn call(&mut self, method: &str, params: Value) -> Value {
        self.next += 1;
        let mut msg = json!({ "id": self.next, "method": method, "params": params });
        if let Some(s) = &self.session {
            msg["sessionId"] = json!(s);
        }
        self.ws.send(Message::text(msg.to_string())).unwrap();
        loop {
            let Message::Text(text) = self.ws.read().unwrap() else { continue };
            let v: Value = serde_json::from_str(&text).unwrap();
            if v["id"] == json!(self.next) {
                assert!(v.get("error").is_none(), "{method}: {v}");
                return v["result"].clone();
            }
        }
    }

    fn eval(&mut self, expression: &str) -> Value {
        let r = self.call("Runtime.evaluate", json!({ "expression": expression, "returnByValue": true }));
        assert!(r.get("exceptionDetails").is_none(), "{expression}: {r}");
        r["result"]["value"].clone()
    }

    /// A left click at the centre of `selector`'s box, at `fx` of its width.
    fn click(&mut self, selector: &str, fx: f64) {
        let r = self.eval(&format!(
            "(() => {{ const r = document.querySelector('{selector}').getBoundingClientRect(); \
             return [r.left, r.top, r.width, r.height]; }})()"
        ));
        let (x, y) = (
            r[0].as_f64().unwrap() + fx * r[2].as_f64().unwrap(),
            r[1].as_f64().unwrap() + 0.5 * r[3].as_f64().unwrap(),
        );
        for kind in ["mousePressed", "mouseReleased"] {
            self.call(
                "Input.dispatchMouseEvent",
                json!({ "type": kind, "x": x, "y": y, "button": "left", "clickCount": 1 }),
            );
        }
    }

    fn wait_for(&mut self, expression: &str, what: &str) {
        let until = Instant::now() + Duration::from_secs(30);
        while self.eval(expression) != json!(true) {
            assert!(Instant::now() < until, "timed out waiting for {what}");
            std::thread::sleep(Duration::from_millis(100));
        }
    }
}

fn fireswarm(args: &[&str], dir: &Path) {
    let o = Command::new(env!("CARGO_BIN_EXE_fireswarm")).args(args).current_dir(dir).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
}

#[test]
fn the_replay_page_plays_seeks_and_shows_the_step_in_a_browser() {
    let Ok(chromium) = std::env::var("FIRESWARM_CHROMIUM") else {
        eprintln!("FIRESWARM_CHROMIUM is not set: the browser test did not run (.ci/run installs Chromium)");
        return;
    };
    let tmp = tempfile::tempdir().unwrap();
    let set = ["--set", "env.duration_s=60", "--set", "eval.episodes=1"];
    fireswarm(&[&["run", "paper-3uav", "--quiet", "--out", "run"][..], &set].concat(), tmp.path());
    fireswarm(&["replay", "run", "--quiet", "--out", "page.html"], tmp.path());

    let mut child = Command::new(&chromium)
        .args([
            "--headless=new",
            "--no-sandbox",
            "--disable-gpu",
            "--no-first-run",
            "--remote-debugging-port=0",
            "--window-size=1400,900",
        ])
        .arg(format!("--user-data-dir={}", tmp.path().join("profile").display()))
        .arg("about:blank")
        .stderr(Stdio::piped())
        .stdout(Stdio::null())
        .spawn()
        .unwrap_or_else(|e| panic!("{chromium}: {e}"));
    let stderr = child.stderr.take().unwrap();
    let _browser = Browser(child);
    let url = BufReader::new(stderr)
        .lines()
        .map_while(Result::ok)
        .find_map(|l| l.split_once("DevTools listening on ").map(|(_, u)| u.trim().to_string()))
        .expect("Chromium printed its DevTools address");
    let (ws, _) = tungstenite::connect(url.as_str()).unwrap();
    let mut cdp = Cdp { ws, next: 0, session: None };
    let page = format!("file://{}", tmp.path().join("page.html").display());
    let target = cdp.call("Target.createTarget", json!({ "url": page }));
    let attached =
        cdp.call("Target.attachToTarget", json!({ "targetId": target["targetId"], "flatten": true }));
    cdp.session = Some(attached["sessionId"].as_str().unwrap().to_string());
    cdp.wait_for(
        "document.readyState === 'complete' && !!document.getElementById('step')",
        "the page to draw its first step",
    );
    assert_eq!(cdp.eval("document.getElementById('step').textContent"), json!("1"));
    let first = cdp.eval("document.getElementById('map-0').toDataURL()");

    // Play: the step advances and the map is redrawn; then pause.
    cdp.click("#play", 0.5);
    cdp.wait_for("Number(document.getElementById('slider').value) >= 5", "playback to advance");
    cdp.click("#play", 0.5);
    assert_eq!(cdp.eval("document.getElementById('play').textContent"), json!("Play"));
    assert_ne!(cdp.eval("document.getElementById('map-0').toDataURL()"), first, "the map changed");

    // Seek half-way along the slider: the panel shows that step, with its values.
    cdp.click("#slider", 0.5);
    let k = cdp.eval("Number(document.getElementById('slider').value)").as_u64().unwrap() as usize;
    assert!((20..40).contains(&k), "half-way along 60 steps, got {k}");
    assert_eq!(cdp.eval("document.getElementById('step').textContent"), json!((k + 1).to_string()));
    let csv = std::fs::read_to_string(tmp.path().join("run/trajectories.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let row: Vec<f64> = csv.lines().nth(1 + 3 * k).unwrap().split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!((row[col("step")], row[col("agent")]), ((k + 1) as f64, 0.0));
    let mut cell = |c: usize| -> f64 {
        cdp.eval(&format!(
            "document.querySelector('#panel table tr:nth-child(2) td:nth-child({c})').textContent"
        ))
        .as_str()
        .unwrap()
        .parse()
        .unwrap()
    };
    assert!((cell(2) - row[col("phi_m")]).abs() <= 0.051, "UAV 0's Phi at step {}", k + 1);
    assert!((cell(3) - row[col("reward")]).abs() <= 0.51, "UAV 0's reward at step {}", k + 1);

    let shot = cdp.call("Page.captureScreenshot", json!({ "format": "png" }));
    let png = base64::engine::general_purpose::STANDARD.decode(shot["data"].as_str().unwrap()).unwrap();
    let keep = Path::new(env!("CARGO_TARGET_TMPDIR")).join("replay-browser.png");
    std::fs::write(&keep, png).unwrap();
    eprintln!("screenshot: {}", keep.display());
}
