//! `kinshape serve` over loopback: the API's answers, its refusals (token,
//! Host, Origin, body cap, bad input, file paths), the event stream and its
//! cancellation, the solve cap, the exports, and the CLI reproducing a
//! design from the problem the page downloads.

mod common;

use std::time::Duration;

use common::http::{
    cli_design_shape, events, long_recover, post, request, server, stream_in_thread, RECOVER,
};
use serde_json::Value;

#[test]
fn the_page_and_the_shipped_problems_are_served() {
    let s = server(|_| {});
    let page = request(
        s.addr(),
        &format!("GET / HTTP/1.1\r\nHost: {}", s.addr()),
        b"",
    );
    assert_eq!(page.status, 200);
    assert!(String::from_utf8_lossy(&page.body).contains("<html"));
    assert!(page
        .header("Content-Security-Policy")
        .unwrap()
        .contains("default-src 'self'"));
    let problems = request(
        s.addr(),
        &format!(
            "GET /problems.json HTTP/1.1\r\nHost: localhost:{}",
            s.addr().port()
        ),
        b"",
    );
    assert_eq!(problems.status, 200);
    assert!(problems.json()["bench_recover_ks2.json"]["design"].is_object());
    assert!(s.url().contains(&format!("token={}", s.token())));
}

#[test]
fn requests_without_the_token_or_from_another_site_are_refused() {
    let s = server(|_| {});
    let (addr, port) = (s.addr(), s.addr().port());
    let no_token = request(
        addr,
        &format!("POST /api/simulate HTTP/1.1\r\nHost: {addr}"),
        RECOVER.as_bytes(),
    );
    assert_eq!(no_token.status, 401);
    let wrong = request(
        addr,
        &format!(
            "POST /api/simulate HTTP/1.1\r\nHost: {addr}\r\nX-Kinshape-Token: 00{}",
            &s.token()[2..]
        ),
        RECOVER.as_bytes(),
    );
    assert_eq!(wrong.status, 401);
    let in_query = request(
        addr,
        &format!(
            "POST /api/simulate?token={} HTTP/1.1\r\nHost: {addr}",
            s.token()
        ),
        RECOVER.as_bytes(),
    );
    assert_eq!(in_query.status, 200);
    let foreign_origin = post(
        &s,
        "/api/simulate",
        "\r\nOrigin: http://evil.example",
        RECOVER,
    );
    assert_eq!(foreign_origin.status, 403);
    assert!(foreign_origin.json()["error"]
        .as_str()
        .unwrap()
        .contains("Origin"));
    // A DNS-rebound name reaches this address with another Host.
    let rebound = request(
        addr,
        &format!(
            "POST /api/simulate HTTP/1.1\r\nHost: evil.example:{port}\r\nX-Kinshape-Token: {}",
            s.token()
        ),
        RECOVER.as_bytes(),
    );
    assert_eq!(rebound.status, 403);
    let rebound_page = request(
        addr,
        &format!("GET / HTTP/1.1\r\nHost: evil.example:{port}"),
        b"",
    );
    assert_eq!(rebound_page.status, 403);
    let own_origin = post(
        &s,
        "/api/simulate",
        &format!("\r\nOrigin: http://localhost:{port}"),
        RECOVER,
    );
    assert_eq!(own_origin.status, 200);
}

#[test]
fn bodies_over_the_cap_get_413() {
    let s = server(|c| c.max_body = 4096);
    let big = format!("{{\"name\": \"{}\"}}", "x".repeat(5000));
    let r = post(&s, "/api/design", "", &big);
    assert_eq!(r.status, 413);
    assert!(r.json()["error"].as_str().unwrap().contains("4096 bytes"));
    // Under the cap the same endpoint reads the body (and finds it incomplete).
    let r = post(&s, "/api/design", "", "{\"name\": \"x\"}");
    assert_eq!(r.status, 400);
    // The documented default.
    assert_eq!(kinshape::serve::MAX_BODY_BYTES, 2 * 1024 * 1024);
}

#[test]
fn bad_input_gets_400_with_the_field_path() {
    let s = server(|_| {});
    let r = post(&s, "/api/design", "", "{\"name\": ");
    assert_eq!(r.status, 400);
    let crossed = RECOVER.replace("\"r_min\": 0.02", "\"r_min\": 0.5");
    let r = post(&s, "/api/design", "", &crossed);
    assert_eq!(r.status, 400);
    let v = r.json();
    assert_eq!(v["field"], "design.constraints.r_min");
    assert_eq!(v["origin"], "problem");
    assert!(
        v["message"].as_str().unwrap().contains("r_min < r_max"),
        "{v}"
    );
    let typo = RECOVER.replace("\"fv\": 120.0", "\"fv\": \"oops(\"");
    let r = post(&s, "/api/simulate", "", &typo);
    assert_eq!(r.status, 400);
    assert!(
        r.json()["field"].as_str().unwrap().starts_with("setup.fv"),
        "{}",
        r.json()
    );
    let r = post(&s, "/api/design", "\r\nX-Kinshape-Client: a b", RECOVER);
    assert_eq!(r.status, 400);
    let endless = long_recover(kinshape::serve::api::MAX_ITERATIONS + 1);
    let r = post(&s, "/api/design", "", &endless);
    assert_eq!(r.status, 400);
    assert_eq!(r.json()["field"], "design.solver.max_iterations");
    let never = RECOVER.replace(
        "\"max_iterations\": 50",
        "\"max_iterations\": 50, \"stagnation\": {\"steps\": 0, \"relative_decrease\": 1e-3}",
    );
    let r = post(&s, "/api/design", "", &never);
    assert_eq!(r.status, 400);
    assert_eq!(
        r.json()["field"],
        "design.solver.stagnation",
        "{}",
        r.json()
    );
}

#[test]
fn no_call_reads_a_path_of_the_machine() {
    let s = server(|_| {});
    let shipped = include_str!("../problems/gems_wheel.json");
    let r = post(&s, "/api/design", "", shipped);
    assert_eq!(r.status, 400);
    assert!(r.json()["field"].as_str().unwrap().ends_with(".csv"));
    let file_shape = RECOVER.replace(
        "\"shape\": {\"formula\": \"0.127*exp(-0.30*cos(theta))\", \"from\": 0.0, \"to\": 6.283185307179586}",
        "\"shape\": {\"file\": \"/etc/passwd\"}",
    );
    assert_ne!(file_shape, RECOVER);
    let r = post(&s, "/api/simulate", "", &file_shape);
    assert_eq!(r.status, 400);
    assert_eq!(r.json()["field"], "shape.file");
    let r = post(
        &s,
        "/api/export",
        "",
        r#"{"shape": {"file": "/etc/passwd"}, "format": "dxf"}"#,
    );
    assert_eq!(r.status, 400);
    assert_eq!(r.json()["field"], "shape.file");
}

#[test]
fn a_design_returns_what_the_library_designs() {
    let s = server(|_| {});
    let r = post(&s, "/api/design", "", RECOVER);
    assert_eq!(r.status, 200);
    let v = r.json();
    let prepared = kinshape::serve::api::prepare_design(RECOVER).unwrap();
    let direct = kinshape::design::solve_prepared(&prepared, kinshape::optim::Silent).unwrap();
    let r_served: Vec<f64> =
        serde_json::from_value(v["shape"]["definition"]["spline"]["r"].clone()).unwrap();
    let r_direct = direct.shape_spec.spline.unwrap().r;
    assert_eq!(r_served, r_direct);
    assert_eq!(v["shape"]["format"], "kinshape-shape");
    assert_eq!(v["summary"]["iterations"], direct.summary.iterations);
    assert!(
        v["summary"]["rms"].as_f64().unwrap() < 5e-4,
        "{}",
        v["summary"]
    );
    // Target against achieved at every target time; the designed run plotted.
    let target = &v["targets"][0];
    assert_eq!(target["channel"], "x");
    let (t, a) = (
        target["target"].as_array().unwrap(),
        target["achieved"].as_array().unwrap(),
    );
    assert_eq!(t.len(), 96);
    assert_eq!(a.len(), t.len());
    let rows = v["trajectory"]["t"].as_array().unwrap().len();
    assert!(rows > 90, "{rows} rows");
    assert_eq!(v["trajectory"]["phi"].as_array().unwrap().len(), rows);
    for c in v["summary"]["constraints"].as_array().unwrap() {
        assert!(c["unit"].is_string() && c["value"].is_number(), "{c}");
    }
}

#[test]
fn the_stream_sends_every_iteration_then_the_result() {
    let s = server(|_| {});
    let r = post(&s, "/api/design", "\r\nAccept: text/event-stream", RECOVER);
    assert_eq!(r.status, 200);
    assert_eq!(r.header("Content-Type"), Some("text/event-stream"));
    let ev = events(&r.body);
    assert_eq!(ev[0].0, "start");
    assert_eq!(ev[0].1["rms_unit"], "m");
    let (last, result) = ev.last().unwrap();
    assert_eq!(last, "result");
    let iterations: Vec<&Value> = ev
        .iter()
        .filter(|e| e.0 == "iteration")
        .map(|e| &e.1)
        .collect();
    assert_eq!(
        iterations.len() as u64,
        result["summary"]["iterations"].as_u64().unwrap()
    );
    for (k, it) in iterations.iter().enumerate() {
        assert_eq!(it["iteration"], k + 1);
        assert!(it["rms_text"].as_str().unwrap().ends_with("mm"));
    }
    // Every iteration carries its iterate's outline, every other sample of
    // the result's shape (the last kept): the first differs from the
    // result, and the last (the solution: a plain solve keeps its last
    // iterate) is those samples of the result to the last bit.
    let samples = |v: &Value| v["samples"].as_array().unwrap().clone();
    let all = samples(&result["shape"]);
    assert_eq!(all.len() % 2, 1);
    let result_samples: Vec<Value> = all.iter().step_by(2).cloned().collect();
    for it in &iterations {
        let outline = &it["outline"];
        assert_eq!(outline["closed"], result["shape"]["closed"]);
        assert_eq!(samples(outline).len(), result_samples.len());
    }
    assert_ne!(samples(&iterations[0]["outline"]), result_samples);
    let last = iterations.last().unwrap();
    assert_eq!(last["rms"], result["summary"]["rms"]);
    assert_eq!(samples(&last["outline"]), result_samples);
    // Where the time went, in the result.
    for key in [
        "read_ms",
        "queued_ms",
        "prepare_ms",
        "solve_ms",
        "first_event_ms",
        "events_ms",
        "respond_ms",
    ] {
        assert!(result["timing"][key].as_f64().unwrap() >= 0.0, "{key}");
    }
}

#[test]
fn a_newer_design_from_the_same_client_cancels_the_running_one() {
    let s = server(|_| {});
    let first = stream_in_thread(s.addr(), s.token().into(), "tab1", long_recover(400));
    std::thread::sleep(Duration::from_millis(400));
    let second = post(&s, "/api/design", "\r\nX-Kinshape-Client: tab1", RECOVER);
    assert_eq!(second.status, 200);
    let ev = first.join().unwrap();
    let (last, data) = ev.last().unwrap();
    assert_eq!(last, "cancelled", "{data}");
    assert!(ev.iter().filter(|e| e.0 == "iteration").count() < 400);
}

#[test]
fn an_edit_the_client_counted_older_than_one_seen_is_refused() {
    let s = server(|_| {});
    let tab = "\r\nX-Kinshape-Client: tab3\r\nX-Kinshape-Edit:";
    let quick = long_recover(1);
    assert_eq!(
        post(&s, "/api/design", &format!("{tab} 5"), &quick).status,
        200
    );
    // Edit 4 reaching the server after edit 5 (another connection) is stale.
    let stale = post(&s, "/api/design", &format!("{tab} 4"), &quick);
    assert_eq!(stale.status, 409, "{}", stale.json());
    assert_eq!(
        post(&s, "/api/design", &format!("{tab} 6"), &quick).status,
        200
    );
    let bad = post(&s, "/api/design", &format!("{tab} soon"), &quick);
    assert_eq!(bad.status, 400);
    assert!(bad.json()["error"]
        .as_str()
        .unwrap()
        .contains("X-Kinshape-Edit"));
}

#[test]
fn the_global_cap_refuses_a_solve_that_waits_too_long() {
    let s = server(|c| {
        c.max_solves = 1;
        c.solve_wait = Duration::from_millis(200);
    });
    let first = stream_in_thread(s.addr(), s.token().into(), "tab1", long_recover(300));
    std::thread::sleep(Duration::from_millis(400));
    let other = post(&s, "/api/design", "\r\nX-Kinshape-Client: tab2", RECOVER);
    assert_eq!(other.status, 503);
    let sim = post(&s, "/api/simulate", "", RECOVER);
    assert_eq!(sim.status, 503);
    // Cancel the first (a newer edit of tab1, which then runs).
    let newer = post(
        &s,
        "/api/design",
        "\r\nX-Kinshape-Client: tab1",
        &long_recover(1),
    );
    assert_eq!(newer.status, 200);
    assert_eq!(first.join().unwrap().last().unwrap().0, "cancelled");
}

#[test]
fn simulate_runs_the_problem_forward() {
    let s = server(|_| {});
    let r = post(&s, "/api/simulate", "", RECOVER);
    assert_eq!(r.status, 200);
    let v = r.json();
    let t = v["trajectory"]["t"].as_array().unwrap();
    assert!((t.last().unwrap().as_f64().unwrap() - 0.8).abs() < 1e-9);
    assert!(v["summary"]["x_end"].as_f64().unwrap().abs() > 0.01);
}

#[test]
fn exports_are_the_export_writers_bytes() {
    let s = server(|_| {});
    let v = post(&s, "/api/design", "", RECOVER).json();
    let shape = v["shape"]["definition"].clone();
    let export = |format: &str, extra: &str| {
        let body = format!("{{\"shape\": {shape}, \"format\": \"{format}\"{extra}}}");
        post(&s, "/api/export", "", &body)
    };
    let dxf = export("dxf", "");
    assert_eq!(dxf.status, 200);
    assert!(dxf
        .header("Content-Disposition")
        .unwrap()
        .contains("kinshape.dxf"));
    let drawing = dxf::Drawing::load(&mut std::io::Cursor::new(&dxf.body)).unwrap();
    assert!(drawing.entities().count() >= 2);
    let svg = export("svg", "");
    assert_eq!(svg.status, 200);
    roxmltree::Document::parse(std::str::from_utf8(&svg.body).unwrap()).unwrap();
    let stl = export("stl", ", \"thickness\": 12");
    assert_eq!(stl.status, 200);
    let triangles = u32::from_le_bytes(stl.body[80..84].try_into().unwrap()) as usize;
    assert_eq!(stl.body.len(), 84 + 50 * triangles);
    let bad = export("dxf", ", \"kerf\": -1");
    assert_eq!(bad.status, 400);
    assert_eq!(bad.json()["field"], "kerf");
    let unknown = export("pdf", "");
    assert_eq!(unknown.status, 400);
    assert_eq!(unknown.json()["field"], "format");
}

#[test]
fn the_downloaded_problem_reproduces_the_page_shape_with_the_cli() {
    let s = server(|_| {});
    let first = post(&s, "/api/design", "", RECOVER).json();
    // The page's next edit: the last solution as the start, a dragged target point.
    let mut problem: Value = serde_json::from_str(RECOVER).unwrap();
    problem["shape"] = first["shape"]["definition"].clone();
    problem["design"]["initial"] = "shape".into();
    let target = &first["targets"][0]["target"];
    let mut value: Vec<f64> = target
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[1].as_f64().unwrap())
        .collect();
    let t: Vec<f64> = target
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p[0].as_f64().unwrap())
        .collect();
    value[40] += 0.01;
    problem["design"]["targets"] =
        serde_json::json!([{"channel": "x", "samples": {"t": t, "value": value}}]);
    // The page's exploring settings for a re-design.
    problem["design"]["solver"]["max_iterations"] = 10.into();
    problem["design"]["solver"]["stagnation"] =
        serde_json::json!({"steps": 2, "relative_decrease": 1e-2});
    let body = problem.to_string();
    let page = post(&s, "/api/design", "", &body).json();
    assert!(page["summary"]["rms"].is_number(), "{page}");
    let cli = cli_design_shape(&body, "serve");
    assert_eq!(cli["definition"], page["shape"]["definition"]);
    assert_eq!(cli["samples"], page["shape"]["samples"]);
}
