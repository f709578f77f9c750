//! `brittle serve` in a real browser: headless Chromium driven over WebDriver (chromedriver).
//! A newcomer's path through the pages — log in, submit a study from the form, watch the
//! progress the event stream writes into the page reach done, open the study page and see its
//! plots render, open a run, download the summary, compare two levels — each step checked.
//! Screenshots of each page are left in the test's folder.
//!
//! Ignored unless `just test` finds chromedriver (Debian: `apt-get install chromium
//! chromium-driver`; `.ci/run` installs them).

mod common;
use common::server::*;
use fantoccini::{ClientBuilder, Locator};
use std::process::{Child, Command, Stdio};
use std::time::Duration;

struct Driver(Child);

impl Drop for Driver {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

fn free_port() -> u16 {
    std::net::TcpListener::bind("127.0.0.1:0").unwrap().local_addr().unwrap().port()
}

/// The chromium flags this machine's closed network needs (no background connections).
const CHROMIUM_ARGS: [&str; 9] = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run", "--disable-background-networking", "--disable-component-update", "--disable-sync", "--window-size=1200,1400"];

#[tokio::test(flavor = "multi_thread")]
#[ignore = "needs chromium and chromedriver (apt-get install chromium chromium-driver); just test runs it when chromedriver is on the PATH"]
async fn browser_submit_watch_progress_open_plots_runs_and_downloads() {
    let (root, token) = root("browser", "walk", &[("small", SMALL)]);
    // A pause after the sixth run keeps the study running while the page is first drawn, so
    // "done" can only come from the event stream.
    let s = start(&root, &["--token-file", root.join("tokens").to_str().unwrap()], &[("BRITTLE_TEST_PAUSE_AFTER_RUNS", "6")]);
    let port = free_port();
    let _driver = Driver(Command::new(std::env::var("BRITTLE_CHROMEDRIVER").unwrap_or_else(|_| "chromedriver".into())).arg(format!("--port={port}")).stdout(Stdio::null()).stderr(Stdio::null()).spawn().expect("chromedriver"));
    let profile = root.join("chromium-profile");
    let mut args: Vec<String> = CHROMIUM_ARGS.iter().map(|s| s.to_string()).collect();
    args.push(format!("--user-data-dir={}", profile.display()));
    let caps = serde_json::json!({ "goog:chromeOptions": { "args": args, "binary": std::env::var("BRITTLE_CHROMIUM").unwrap_or_else(|_| "/usr/bin/chromium".into()) } });
    let mut builder = ClientBuilder::new(hyper_util::client::legacy::connect::HttpConnector::new());
    builder.capabilities(caps.as_object().unwrap().clone());
    let mut connected = None;
    for _ in 0..100 {
        if let Ok(c) = builder.connect(&format!("http://127.0.0.1:{port}")).await {
            connected = Some(c);
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let c = connected.expect("chromedriver did not answer");
    let shot = |name: &'static str, png: Vec<u8>| std::fs::write(root.join(format!("{name}.png")), png).unwrap();

    // Log in with the token, then submit the study from the form.
    c.goto(&s.base).await.unwrap();
    c.find(Locator::Css("input[name=token]")).await.unwrap().send_keys(&token).await.unwrap();
    c.find(Locator::Css("nav button")).await.unwrap().click().await.unwrap();
    c.wait().at_most(Duration::from_secs(10)).for_element(Locator::Css("select[name=study]")).await.unwrap().select_by_value("small").await.unwrap();
    c.find(Locator::Css("input[name=quick]")).await.unwrap().click().await.unwrap();
    c.find(Locator::Css("#submit button[type=submit]")).await.unwrap().click().await.unwrap();
    // (A click does not wait for the page it leads to: each step waits for what it looks for.)
    let first = c.wait().at_most(Duration::from_secs(10)).for_element(Locator::Css("#job-1 td.state")).await.unwrap().text().await.unwrap();
    assert!(first == "queued" || first == "running", "the page was drawn with the study {first}");
    // The stream turns the row to done, with every run counted.
    c.wait().at_most(Duration::from_secs(90)).for_element(Locator::Css("#job-1 td.state-done")).await.unwrap();
    assert_eq!(c.find(Locator::Css("#job-1 td.done")).await.unwrap().text().await.unwrap(), "12/12");
    shot("studies", c.screenshot().await.unwrap());

    // The study page: every plot drawn.
    c.find(Locator::Css("#job-1 a[href='/studies/small']")).await.unwrap().click().await.unwrap();
    c.wait().at_most(Duration::from_secs(10)).for_element(Locator::Css("img.plot")).await.unwrap();
    // The plots load lazily: each is scrolled into view until all are drawn (10 s at most).
    let mut drawn = serde_json::Value::Null;
    for _ in 0..100 {
        drawn = c.execute("for (const i of document.images) i.scrollIntoView(); return Array.from(document.images).filter(i => i.complete && i.naturalWidth > 0).length + '/' + document.images.length", vec![]).await.unwrap();
        if drawn.as_str() == Some("3/3") {
            break;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    assert_eq!(drawn.as_str(), Some("3/3"), "plots drawn / plots");
    c.execute("window.scrollTo(0, 0)", vec![]).await.unwrap();
    shot("study", c.screenshot().await.unwrap());

    // A run's page from the run table.
    c.find(Locator::Css("a[href='/studies/small/runs/L0-R0-C3']")).await.unwrap().click().await.unwrap();
    c.wait().at_most(Duration::from_secs(10)).for_element(Locator::Css("form[action$='/replay']")).await.unwrap();
    assert_eq!(c.find(Locator::Css("h1")).await.unwrap().text().await.unwrap(), "small · L0-R0-C3");
    shot("run", c.screenshot().await.unwrap());

    // The summary downloaded from the page is the file.
    c.goto(&format!("{}/studies/small", s.base)).await.unwrap();
    let got = c.execute_async("const done = arguments[arguments.length - 1]; fetch(document.querySelector(\"a[href$='/summary.csv']\").href).then(r => r.text()).then(done)", vec![]).await.unwrap();
    assert_eq!(got.as_str(), Some(std::fs::read_to_string(root.join("results/small/summary.csv")).unwrap().as_str()));

    // Two levels side by side at the same crack lengths.
    c.goto(&format!("{}/compare?a=small&b=small&la=0&lb=0.16", s.base)).await.unwrap();
    let rows = c.find_all(Locator::Css("table tr")).await.unwrap().len();
    assert_eq!(rows, 4, "a header and the three crack lengths");
    shot("compare", c.screenshot().await.unwrap());
    c.close().await.unwrap();
}
