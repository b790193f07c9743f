//! Trace records, JSON lines, deterministic runs and replay.

use std::time::Duration;

use runtime::testing::{Demo, DemoEvent};
use runtime::{
    Process, Sim, Source, StopMode, Threads, Timer, TraceRecord, Tracer, read_jsonl, replay,
};

const T: Duration = Duration::from_secs(5);

/// A run with timers, posts, sends, a transition, an unhandled event and a
/// panic taken by the exception event, traced.
fn scripted_run(tracer: &Tracer) -> Vec<runtime::ShutdownReport> {
    let mut sim = Sim::new();
    let a = sim.add(
        Process::<Demo<true>>::new("a", Demo::default(), 0)
            .tracer(tracer)
            .timer(Timer::every(Duration::from_millis(10), DemoEvent::Tick, 0))
            .timer(Timer::once(Duration::from_millis(25), DemoEvent::Toggle, 0)),
    );
    let b = sim.add(Process::<Demo>::new("b", Demo::default(), 0).tracer(tracer));
    for i in 0..20u64 {
        a.post(DemoEvent::Check, i).expect("room");
        b.post(DemoEvent::Toggle, i).expect("room");
        if i == 7 {
            a.post(DemoEvent::Panic, i).expect("room");
            b.post(DemoEvent::Bogus, i).expect("room");
        }
        let _ = sim.send(&b, DemoEvent::Check, i, T);
        sim.run_for(Duration::from_millis(3));
    }
    sim.shutdown(StopMode::Drain)
}

fn payload_of(_: &TraceRecord) -> u64 {
    0
}

#[test]
fn records_have_the_fsm_sim_fields_plus_time_process_and_latency() {
    let tracer = Tracer::ring(10_000);
    scripted_run(&tracer);
    let records = tracer.records_of("b");
    let init = &records[0];
    assert_eq!((init.event.as_deref(), init.from.as_deref()), (None, None));
    assert_eq!(
        (&*init.to, &*init.outcome, init.source),
        ("Ready", "init", Source::Start)
    );
    assert_eq!(init.actions, ["init"]);
    let toggle = &records[1];
    assert_eq!(toggle.event.as_deref(), Some("Toggle"));
    assert_eq!(
        (toggle.from.as_deref(), &*toggle.to),
        (Some("Ready"), "Other")
    );
    assert_eq!(
        (&*toggle.outcome, toggle.source, toggle.seq),
        ("transition", Source::Post, 1)
    );
    let check = &records[2];
    assert_eq!(
        (check.source, check.reply.as_deref()),
        (Source::Send, Some("ok"))
    );
    assert!(records.iter().any(|r| r.outcome == "unhandled"));
    // The panic of process a: its record, then the exception event's.
    let a = tracer.records_of("a");
    let panic = a
        .iter()
        .position(|r| r.outcome == "panic")
        .expect("panic record");
    assert!(
        a[panic]
            .message
            .as_deref()
            .is_some_and(|m| m.contains("explode"))
    );
    assert_eq!(a[panic].actions, ["explode"]);
    assert_eq!(a[panic + 1].source, Source::Exception);
    assert_eq!(a[panic + 1].event.as_deref(), Some("Exception"));
    assert_eq!(a[panic + 1].reply.as_deref(), Some("error"));
    // Virtual time: t is on the virtual clock, latency is zero.
    assert!(
        a.iter()
            .any(|r| r.source == Source::Timer && r.t == 10_000_000)
    );
    assert!(a.iter().all(|r| r.latency == 0));
    let json = toggle.to_json();
    assert!(json.starts_with(r#"{"t":0,"process":"b","seq":1,"chain":0,"source":"post","event":"Toggle","from":"Ready","to":"Other","actions":["toggle"],"outcome":"transition","latency":0}"#), "{json}");
}

#[test]
fn the_same_inputs_give_identical_traces() {
    let first = Tracer::ring(10_000);
    let second = Tracer::ring(10_000);
    let r1 = scripted_run(&first);
    let r2 = scripted_run(&second);
    assert_eq!(r1, r2);
    assert!(first.total() > 50);
    assert_eq!(first.records(), second.records());
}

#[test]
fn replay_reproduces_the_trace_of_each_process() {
    let tracer = Tracer::ring(10_000);
    scripted_run(&tracer);
    let a = tracer.records_of("a");
    let report = replay(&mut Demo::<true>::default(), &a, payload_of).expect("replayable");
    // Payloads are not traced: Check answers depend on them, so feed the
    // recorded replies back instead: with payload 0 every Check is Reply-Ok.
    assert!(
        report.mismatch.is_some(),
        "payload-dependent replies must differ"
    );
    let b = tracer.records_of("b");
    let by_reply = |r: &TraceRecord| match r.reply.as_deref() {
        Some("error") => 1,
        _ => 0,
    };
    let report = replay(&mut Demo::<false>::default(), &b, by_reply).expect("replayable");
    assert!(report.matches(), "{:?}", report.mismatch);
    assert_eq!(report.compared, b.len());
    // The panic message quotes its payload (7).
    let a_payload = |r: &TraceRecord| {
        if r.event.as_deref() == Some("Panic") {
            7
        } else {
            by_reply(r)
        }
    };
    let report = replay(&mut Demo::<true>::default(), &a, a_payload).expect("replayable");
    assert!(report.matches(), "{:?}", report.mismatch);
    assert!(report.inputs > 20);
}

#[test]
fn replay_finds_the_first_difference() {
    let tracer = Tracer::ring(10_000);
    scripted_run(&tracer);
    let mut b = tracer.records_of("b");
    b[3].to = "Elsewhere".into();
    let by_reply = |r: &TraceRecord| u64::from(r.reply.as_deref() == Some("error"));
    let report = replay(&mut Demo::<false>::default(), &b, by_reply).expect("replayable");
    let mismatch = report.mismatch.expect("a difference");
    assert_eq!(mismatch.index, 3);
    assert_eq!(
        mismatch.expected.map(|r| r.to.into_owned()).as_deref(),
        Some("Elsewhere")
    );
    b[3].event = Some("NoSuchEvent".into());
    b[3].chain = 0;
    assert!(matches!(
        replay(&mut Demo::<false>::default(), &b, by_reply),
        Err(runtime::ReplayError::UnknownEvent { index: 3, .. })
    ));
    let all = tracer.records();
    assert!(matches!(
        replay(&mut Demo::<false>::default(), &all, by_reply),
        Err(runtime::ReplayError::MixedProcesses { .. })
    ));
}

#[test]
fn a_jsonl_trace_reads_back_and_replays() {
    let dir = std::env::temp_dir().join(format!("runtime-trace-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("trace.jsonl");
    let tracer = Tracer::with_jsonl(16, &path).expect("create");
    scripted_run(&tracer);
    tracer.flush().expect("flush");
    assert_eq!(tracer.records().len(), 16, "the ring keeps the latest 16");
    let text = std::fs::read_to_string(&path).expect("read");
    let records = read_jsonl(&text).expect("parse");
    assert_eq!(records.len() as u64, tracer.total());
    assert_eq!(&records[records.len() - 16..], &tracer.records()[..]);
    let b: Vec<_> = records.into_iter().filter(|r| &*r.process == "b").collect();
    let by_reply = |r: &TraceRecord| u64::from(r.reply.as_deref() == Some("error"));
    let report = replay(&mut Demo::<false>::default(), &b, by_reply).expect("replayable");
    assert!(report.matches(), "{:?}", report.mismatch);
    let bad = read_jsonl("{\"t\":1}\n").expect_err("not a record");
    assert_eq!(bad.line, 1);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn threads_and_sim_give_the_same_dispatches_for_the_same_inputs() {
    let inputs: Vec<(DemoEvent, u64)> = (0..300u64)
        .map(|i| match i % 6 {
            0 => (DemoEvent::Toggle, i),
            1 => (DemoEvent::Check, i),
            2 => (DemoEvent::Bogus, i),
            3 => (DemoEvent::Quiet, i),
            4 => (DemoEvent::Panic, i),
            _ => (DemoEvent::Get, i),
        })
        .collect();
    let run_sim = || {
        let tracer = Tracer::ring(100_000);
        let mut sim = Sim::new();
        let a = sim.add(Process::<Demo<true>>::new("a", Demo::default(), 0).tracer(&tracer));
        let answers: Vec<_> = inputs.iter().map(|&(e, p)| sim.send(&a, e, p, T)).collect();
        sim.shutdown(StopMode::Drain);
        (answers, tracer.records())
    };
    let run_threads = || {
        let tracer = Tracer::ring(100_000);
        let mut threads = Threads::new();
        let a = threads
            .spawn(Process::<Demo<true>>::new("a", Demo::default(), 0).tracer(&tracer))
            .expect("spawn");
        let answers: Vec<_> = inputs.iter().map(|&(e, p)| a.send(e, p, T)).collect();
        threads.shutdown(StopMode::Drain);
        (answers, tracer.records())
    };
    let (sim_answers, sim_trace) = run_sim();
    let (thread_answers, thread_trace) = run_threads();
    assert_eq!(sim_answers, thread_answers);
    let behaviour = |t: &[TraceRecord]| {
        t.iter()
            .map(|r| TraceRecord {
                t: 0,
                ..r.behaviour()
            })
            .collect::<Vec<_>>()
    };
    assert_eq!(behaviour(&sim_trace), behaviour(&thread_trace));
    assert!(thread_trace.iter().any(|r| r.latency > 0));
}
