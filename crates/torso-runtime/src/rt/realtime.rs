//! Optional real-time set-up of the loop thread: SCHED_FIFO and locked memory. Both need
//! privileges (CAP_SYS_NICE, an rtprio and memlock ulimit); without them the loop runs anyway
//! and the caller gets a warning to show.

use thread_priority::ThreadPriority;
use thread_priority::unix::{
    RealtimeThreadSchedulePolicy, ThreadSchedulePolicy, set_thread_priority_and_policy,
    thread_native_id,
};

/// Makes the calling thread SCHED_FIFO at `priority` (1–99) and locks the process's memory.
/// Returns a warning per step that failed.
pub fn make_realtime(priority: u8) -> Vec<String> {
    let mut warnings = Vec::new();
    match priority.try_into() {
        Ok(p) => {
            if let Err(e) = set_thread_priority_and_policy(
                thread_native_id(),
                ThreadPriority::Crossplatform(p),
                ThreadSchedulePolicy::Realtime(RealtimeThreadSchedulePolicy::Fifo),
            ) {
                warnings.push(format!(
                    "SCHED_FIFO {priority} not set ({e:?}); the loop runs with normal priority \
                     (grant CAP_SYS_NICE or an rtprio limit to use it)"
                ));
            }
        }
        Err(e) => warnings.push(format!("priority {priority}: {e}")),
    }
    use rustix::mm::{MlockAllFlags, mlockall};
    if let Err(e) = mlockall(MlockAllFlags::CURRENT | MlockAllFlags::FUTURE) {
        warnings.push(format!(
            "memory not locked ({e}); page faults may delay the loop (raise the memlock limit)"
        ));
    }
    warnings
}
