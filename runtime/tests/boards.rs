//! Boards: one writer, many readers, no torn values, readers never block.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use runtime::board;

#[test]
fn readers_see_the_initial_value_then_each_publish() {
    let (mut writer, reader) = board([0.0f64; 6]);
    assert_eq!(reader.version(), 0);
    assert_eq!(reader.get(), [0.0; 6]);
    assert!(reader.newer_than(0).is_none());
    let other = writer.reader();
    assert_eq!(writer.publish([1.0; 6]), 1);
    assert_eq!(other.get(), [1.0; 6]);
    let latest = reader.newer_than(0).expect("newer");
    assert_eq!((latest.version, latest.value), (1, [1.0; 6]));
    assert_eq!(reader.with(|s| s.value[3]), 1.0);
}

#[test]
fn concurrent_readers_never_see_a_torn_value() {
    // A 64-word value: a torn read would mix two publishes.
    let (mut writer, reader) = board([0u64; 64]);
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let readers: Vec<_> = (0..2)
            .map(|_| {
                let reader = reader.clone();
                let stop = &stop;
                scope.spawn(move || {
                    let mut reads = 0u64;
                    let mut last = 0;
                    while !stop.load(Ordering::Relaxed) {
                        let latest = reader.latest();
                        let first = latest.value[0];
                        assert!(latest.value.iter().all(|&w| w == first), "torn value");
                        assert_eq!(first, latest.version);
                        assert!(latest.version >= last, "versions go forward");
                        last = latest.version;
                        reads += 1;
                    }
                    reads
                })
            })
            .collect();
        let start = Instant::now();
        let mut n = 0;
        while start.elapsed() < Duration::from_millis(200) {
            n += 1;
            writer.publish([n; 64]);
        }
        stop.store(true, Ordering::Relaxed);
        for r in readers {
            assert!(r.join().expect("reader") > 0);
        }
        assert!(
            n > 100,
            "the writer was never blocked for long: {n} publishes"
        );
    });
    assert_eq!(reader.get()[63], reader.version());
}

#[test]
fn large_values_are_shared_not_copied() {
    let (mut writer, reader) = board(vec![0u8; 640 * 480]);
    let image = vec![7u8; 640 * 480];
    writer.publish(image);
    let a = reader.latest();
    let b = reader.latest();
    assert!(std::ptr::eq(a.value.as_ptr(), b.value.as_ptr()));
    assert_eq!(a.value[1000], 7);
}

#[test]
fn a_mirrored_board_hands_each_publish_to_its_mirror_before_the_readers_see_it() {
    use std::sync::{Arc, Mutex};
    let (writer, reader) = board(0u32);
    let seen = Arc::new(Mutex::new(Vec::new()));
    let log = seen.clone();
    let probe = reader.clone();
    let mut writer = writer.mirrored(Box::new(move |version, value: &u32| {
        // The local readers still hold the previous value.
        log.lock()
            .unwrap()
            .push((version, *value, probe.latest().version));
    }));
    writer.publish(5);
    writer.publish(7);
    assert_eq!(*seen.lock().unwrap(), [(1, 5, 0), (2, 7, 1)]);
    assert_eq!(reader.get(), 7);
    assert_eq!(reader.version(), 2);
}
