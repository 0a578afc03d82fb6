//! `sim::serve` over paddysim's native protocol, on 127.0.0.1: the real controller run on
//! the client's side of the link gives `paddysim run`'s bytes, a lock-step session is
//! deterministic, and what a client does wrong is counted, never fatal.
#![allow(clippy::unwrap_used)]

use controller::controller::{AttitudeSample, PotentiometerReading, RearWheel, Status};
use controller::servo::Direction;
use controller::Controller;
use serde_json::{json, Value};
use sim::serve::native::{read_frame, write_frame, write_json, ReadFrame};
use sim::serve::session::{serve_native, Pace, SessionOptions, SessionOutput};
use std::io::{BufReader, Write};
use std::net::{TcpListener, TcpStream};

fn scenario(name: &str) -> scenarios::Scenario {
    scenarios::builtin::get(name)
        .expect("a built-in scenario")
        .expect("valid")
}

const LOCKSTEP: SessionOptions = SessionOptions {
    pace: Pace::Lockstep,
    watchdog_s: 0.5,
    reply_timeout_s: 20.0,
};

/// A session of `name` (seed `seed`) served on an ephemeral port, driven by `client`
/// (given the port): the session's output and what the client returned.
fn session<T: Send + 'static>(
    name: &str,
    seed: u64,
    opts: SessionOptions,
    client: impl FnOnce(u16) -> T + Send + 'static,
) -> (SessionOutput, T) {
    let s = scenario(name);
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let client = std::thread::spawn(move || client(port));
    let mut quiet = |_: &str| {};
    let out = serve_native(&s, seed, &listener, &opts, &mut quiet).expect("the session runs");
    (out, client.join().expect("the client ran"))
}

/// A JSON frame's value, `None` for an NMEA frame (whose arrival and bytes are given).
enum Frame {
    Json(Value),
    Nmea(f64, Vec<u8>),
    Closed,
}

fn next(r: &mut impl std::io::Read) -> Frame {
    match read_frame(r).unwrap() {
        ReadFrame::Frame(f) if f[0] == b'J' => {
            Frame::Json(serde_json::from_slice(&f[1..]).unwrap())
        }
        ReadFrame::Frame(f) if f[0] == b'N' => {
            let t = f64::from_be_bytes(f[1..9].try_into().unwrap());
            Frame::Nmea(t, f[9..].to_vec())
        }
        _ => Frame::Closed,
    }
}

/// Connect, read the hello, say ours.
fn connect(port: u16, hello: Value) -> (BufReader<TcpStream>, TcpStream, Value) {
    let stream = TcpStream::connect(("127.0.0.1", port)).unwrap();
    stream.set_nodelay(true).unwrap();
    let mut w = stream.try_clone().unwrap();
    let mut r = BufReader::new(stream);
    let Frame::Json(server_hello) = next(&mut r) else {
        panic!("no hello")
    };
    write_json(&mut w, &hello).unwrap();
    (r, w, server_hello)
}

fn stepper(rate_hz: f64) -> Value {
    let c = controller::servo::StepperCommand::from_signed_rate_hz(rate_hz);
    json!({
        "rate_hz": c.step_rate_hz,
        "direction": if c.direction == Direction::Positive { "positive" } else { "negative" },
    })
}

fn status_json(st: &Status) -> Value {
    json!({
        "mode": st.mode.as_str(),
        "pass": st.pass,
        "estimate": st.estimate,
        "offset_m": st.offset_m,
        "target_angle_rad": st.target_angle_rad,
        "steer_target_rad": st.steer_target_rad,
        "brake": st.brake.map(|b| json!({
            "wheel": if b.wheel == RearWheel::Left { "left" } else { "right" },
            "fraction": b.fraction,
        })),
    })
}

/// The real controller as a network client, its servo on its own side: what the
/// simulation's `ControllerDriver` does, over the link. Returns the `end` message.
fn controller_client(port: u16) -> Value {
    let (mut r, mut w, hello) = connect(
        port,
        json!({"type": "hello", "version": 1, "servo": "client", "name": "controller"}),
    );
    let cfg: controller::config::ControllerConfig =
        serde_json::from_value(hello["scenario"]["controller"].clone()).unwrap();
    let mut ctl = Controller::new(cfg).unwrap();
    loop {
        let m = match next(&mut r) {
            Frame::Nmea(t, bytes) => {
                let _ = ctl.on_nmea(t, &bytes);
                continue;
            }
            Frame::Json(m) => m,
            Frame::Closed => panic!("closed before the end"),
        };
        let t = m["t_s"].as_f64().unwrap_or(0.0);
        let answer = match m["type"].as_str().unwrap() {
            "attitude" => {
                let a = AttitudeSample {
                    heading_rad: m["heading_rad"].as_f64().unwrap(),
                    yaw_rate_radps: m["yaw_rate_radps"].as_f64().unwrap(),
                    roll_rad: m["roll_rad"].as_f64().unwrap(),
                    pitch_rad: m["pitch_rad"].as_f64().unwrap(),
                };
                let _ = ctl.on_attitude(t, a);
                continue;
            }
            "pot" => {
                let counts = m["counts"].as_u64().unwrap() as u16;
                let c = ctl
                    .on_potentiometer(t, PotentiometerReading { counts })
                    .unwrap();
                json!({"type": "command", "answers": m["request"], "stepper": stepper(c.signed_rate_hz())})
            }
            "tick" => {
                let st = ctl.tick(t).unwrap();
                json!({
                    "type": "command",
                    "answers": m["request"],
                    "stepper": stepper(st.command.signed_rate_hz()),
                    "status": status_json(&st),
                })
            }
            "end" => return m,
            other => panic!("unexpected {other}"),
        };
        write_json(&mut w, &answer).unwrap();
    }
}

#[test]
fn the_controller_over_the_link_gives_paddysim_runs_bytes() {
    for (name, seed) in [("paper-row-0.7", 3), ("go-turn-back", 1)] {
        let (out, end) = session(name, seed, LOCKSTEP, controller_client);
        let run = sim::world::run::run(&scenario(name), seed, true).unwrap();
        let pretty = |s| serde_json::to_string_pretty(s).unwrap();
        assert_eq!(pretty(&out.run.summary), pretty(&run.summary), "{name}");
        assert_eq!(
            sim::world::log::ticks_csv(out.run.ticks.as_deref().unwrap()),
            sim::world::log::ticks_csv(run.ticks.as_deref().unwrap()),
            "{name}: log.csv"
        );
        assert_eq!(end["summary"], serde_json::to_value(&run.summary).unwrap());
        let c = &out.counts;
        assert_eq!(
            (c.malformed, c.refused, c.stale, c.reply_timeouts),
            (0, 0, 0, 0),
            "{c:?}"
        );
        assert_eq!(c.commands, c.round_trips);
        assert!(run.summary.counts.controller_ticks > 100);
    }
}

/// A client that steers straight at every tick, after doing `mischief` once.
fn straight_client(port: u16, mischief: fn(&mut TcpStream)) -> u64 {
    let (mut r, mut w, _) = connect(port, json!({"type": "hello", "version": 1}));
    mischief(&mut w);
    let mut ticks = 0;
    loop {
        match next(&mut r) {
            Frame::Json(m) if m["type"] == "tick" => {
                ticks += 1;
                let answer =
                    json!({"type": "command", "answers": m["request"], "steer_angle_rad": 0.0});
                write_json(&mut w, &answer).unwrap();
            }
            Frame::Json(m) if m["type"] == "end" => return ticks,
            Frame::Closed => return ticks,
            _ => {}
        }
    }
}

#[test]
fn bad_frames_are_counted_and_the_run_goes_on() {
    let (out, ticks) = session("paper-row-0.7", 1, LOCKSTEP, |port| {
        straight_client(port, |w| {
            write_frame(w, b'J', b"{not json").unwrap();
            write_frame(w, b'J', br#"{"type":"teleport"}"#).unwrap();
            write_frame(w, b'J', br#"{"type":"command","steer_angle_rad":7.0}"#).unwrap();
            write_frame(w, b'X', b"?").unwrap();
            // Answers to no request, stale.
            for _ in 0..3 {
                write_frame(
                    w,
                    b'J',
                    br#"{"type":"command","answers":999999,"steer_angle_rad":0.3}"#,
                )
                .unwrap();
            }
            w.flush().unwrap();
        })
    });
    let c = &out.counts;
    assert_eq!(
        (c.malformed, c.unknown, c.refused, c.stale),
        (2, 1, 1, 3),
        "{c:?}"
    );
    assert_eq!(out.ended, "duration", "{c:?}");
    assert_eq!(ticks, out.run.summary.counts.controller_ticks);
    assert!(c.link_lost.is_none(), "{c:?}");
}

#[test]
fn a_client_that_vanishes_mid_frame_ends_the_session_with_its_output() {
    let (out, ()) = session("paper-row-0.7", 1, LOCKSTEP, |port| {
        let (mut r, mut w, _) = connect(port, json!({"type": "hello", "version": 1}));
        let mut ticks = 0;
        loop {
            let Frame::Json(m) = next(&mut r).into_json() else {
                return;
            };
            if m["type"] == "tick" {
                ticks += 1;
                if ticks == 20 {
                    // Half a frame, then gone.
                    w.write_all(&100u32.to_be_bytes()).unwrap();
                    w.write_all(b"J{\"type\":").unwrap();
                    // The end after it (a close with unread data would reset instead).
                    w.shutdown(std::net::Shutdown::Write).unwrap();
                    while !matches!(next(&mut r), Frame::Closed) {}
                    return;
                }
                let answer =
                    json!({"type": "command", "answers": m["request"], "steer_angle_rad": 0.0});
                write_json(&mut w, &answer).unwrap();
            }
        }
    });
    let c = &out.counts;
    assert_eq!(c.truncated, 1, "{c:?}");
    assert!(out.ended.starts_with("link lost"), "{}", out.ended);
    let t = out.run.summary.sim_time_s;
    assert!((3.0..5.0).contains(&t), "stopped at {t} s");
    assert_eq!(out.run.summary.counts.controller_ticks, 20);
}

impl Frame {
    /// An NMEA frame as an empty JSON value (for loops over requests).
    fn into_json(self) -> Frame {
        match self {
            Frame::Nmea(_, _) => Frame::Json(Value::Null),
            other => other,
        }
    }
}

#[test]
fn a_wrong_version_is_refused_and_the_next_client_is_taken() {
    let (out, (refusal, ticks)) = session("paper-row-0.7", 1, LOCKSTEP, |port| {
        let (mut r, _w, _) = connect(port, json!({"type": "hello", "version": 99}));
        let Frame::Json(refusal) = next(&mut r) else {
            panic!("no error")
        };
        (refusal, straight_client(port, |_| {}))
    });
    assert_eq!(refusal["type"], "error");
    let message = refusal["message"].as_str().unwrap();
    assert!(message.contains("version 99"), "{message}");
    assert_eq!(out.counts.handshakes_refused, 1);
    assert_eq!(ticks, out.run.summary.counts.controller_ticks);
}

#[test]
fn paced_a_silent_client_is_held_then_stopped_by_the_watchdog() {
    let opts = SessionOptions {
        pace: Pace::Paced { speedup: 40.0 },
        watchdog_s: 2.0,
        reply_timeout_s: 5.0,
    };
    let (out, ()) = session("paper-row-0.7", 1, opts, |port| {
        let (mut r, mut w, _) = connect(port, json!({"type": "hello", "version": 1}));
        let mut answered = 0;
        loop {
            match next(&mut r) {
                Frame::Json(m) if m["type"] == "tick" && answered < 10 => {
                    answered += 1;
                    let c = json!({"type": "command", "steer_angle_rad": 0.05});
                    write_json(&mut w, &c).unwrap();
                }
                Frame::Json(m) if m["type"] == "end" => return,
                Frame::Closed => return,
                _ => {}
            }
        }
    });
    let c = &out.counts;
    // Once the commands stop (and, on a loaded machine, perhaps between two of them).
    assert!(c.watchdog_stops >= 1, "{c:?}");
    let ticks = out.run.ticks.as_deref().unwrap();
    assert!(ticks[ticks.len() - 50..]
        .iter()
        .all(|t| t.step_rate_hz == 0.0));
    assert!(c.late_ticks > 100, "{c:?}");
    assert_eq!(c.commands, 10, "{c:?}");
    assert_eq!(out.ended, "duration");
    // 60 s at 40 times real time: 1.5 s of wall time, not as fast as it could.
    assert!(out.wall_s > 1.3, "{} s", out.wall_s);
}

#[test]
fn an_oversize_frame_loses_the_link() {
    let (out, ()) = session("paper-row-0.7", 1, LOCKSTEP, |port| {
        let (_r, mut w, _) = connect(port, json!({"type": "hello", "version": 1}));
        w.write_all(&u32::MAX.to_be_bytes()).unwrap();
        std::thread::sleep(std::time::Duration::from_millis(200));
    });
    assert_eq!(out.counts.oversize, 1);
    assert!(out.ended.starts_with("link lost"), "{}", out.ended);
}

#[test]
fn a_receiver_set_to_send_vtg_sends_it_after_each_gga() {
    let mut s = scenario("paper-row-0.7");
    s.sensors.gps.vtg = true;
    let listener = TcpListener::bind("127.0.0.1:0").unwrap();
    let port = listener.local_addr().unwrap().port();
    let client = std::thread::spawn(move || {
        let (mut r, mut w, _) = connect(port, json!({"type": "hello", "version": 1}));
        let mut lines = Vec::new();
        loop {
            match next(&mut r) {
                Frame::Nmea(t, bytes) => lines.push((t, bytes)),
                Frame::Json(m) if m["type"] == "tick" => {
                    let answer =
                        json!({"type": "command", "answers": m["request"], "steer_angle_rad": 0.0});
                    write_json(&mut w, &answer).unwrap();
                }
                Frame::Json(m) if m["type"] == "end" => return lines,
                Frame::Closed => return lines,
                _ => {}
            }
        }
    });
    let mut quiet = |_: &str| {};
    serve_native(&s, 2, &listener, &LOCKSTEP, &mut quiet).expect("the session runs");
    let lines = client.join().unwrap();
    assert!(lines.len() >= 20, "{} lines", lines.len());
    for pair in lines.chunks(2) {
        let [(t_gga, gga), (t_vtg, vtg)] = pair else {
            panic!("a GGA without its VTG")
        };
        assert!(gga.starts_with(b"$GPGGA,") && vtg.starts_with(b"$GPVTG,"));
        assert!(t_vtg > t_gga);
        let controller::nmea::Sentence::Vtg(v) = controller::nmea::parse(vtg).unwrap() else {
            panic!("not a VTG")
        };
        // The machine drives its row at 0.7 m/s; the first fix has no velocity yet.
        if *t_gga > 1.5 {
            let speed = v.speed_mps().unwrap();
            assert!((speed - 0.7).abs() < 0.15, "{speed} m/s at {t_gga} s");
        }
    }
}
