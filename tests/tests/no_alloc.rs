//! Dispatch allocates nothing: a counting global allocator (this test binary
//! only) sees no allocation while generated machines dispatch events, on
//! every rule that needs bookkeeping: exits/entries three levels deep,
//! exceptions, next events, the `Dialog-Call` stack, `Dialog-Return`.

use runtime::machine::{ActionResult, Ctx, StateMachine};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fsm_macros::machine!("../fsm-lang/tests/fixtures/codegen/deep.fsm");

/// Raises `Drop` from `Write-File` and sets `Next` from `Greet`, so exception
/// and next-event paths run too.
#[derive(Default)]
struct Actions {
    calls: u64,
}

macro_rules! plain {
    ($($name:ident),*) => {
        $(fn $name(&mut self, _: &mut Ctx<'_, deep::Event, u32>) -> ActionResult {
            self.calls += 1;
            Ok(())
        })*
    };
}

impl deep::Actions for Actions {
    type Payload = u32;
    plain!(
        open_session,
        close_session,
        note_drop,
        show_menu,
        resume,
        farewell,
        open_editor,
        show_next,
        unlock_document,
        lock_document,
        reload,
        insert_key,
        flush,
        busy,
        show_offline,
        dial
    );
    fn greet(&mut self, ctx: &mut Ctx<'_, deep::Event, u32>) -> ActionResult {
        if *ctx.payload() == 1 {
            ctx.set_next(deep::Event::Next);
        }
        Ok(())
    }
    fn write_file(&mut self, ctx: &mut Ctx<'_, deep::Event, u32>) -> ActionResult {
        if *ctx.payload() == 2 {
            ctx.raise(deep::Event::Done);
        }
        Ok(())
    }
}

#[test]
fn dispatch_does_not_allocate() {
    use deep::Event::*;
    let script = [
        (Edit, 0),
        (Key, 0),
        (Save, 2),
        (Help, 0),
        (Back, 0),
        (Ping, 0),
        (Drop, 0),
        (Connect, 1),
        (Edit, 0),
        (Back, 0),
        (Help, 0),
        (Help, 0),
        (Back, 0),
        (Next, 0),
    ];
    let mut m = deep::Machine::new(Actions::default());
    m.start(&0, &mut ());
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    let mut steps = 0;
    for _ in 0..100 {
        for &(event, payload) in &script {
            steps += m.dispatch(event, &payload, &mut ()).steps;
        }
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    assert_eq!(after - before, 0, "allocations during {steps} steps");
    assert!(steps > 1400, "the script ran ({steps} steps)");
    assert!(m.actions().calls > 0);
}
