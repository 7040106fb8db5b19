//! FMU states (fmi2GetFMUstate and friends): the [`FmuState`] handle, the
//! registry that frees the states whose handles were dropped, and the state
//! calls of [`FmuSlave`].

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};

use fmi2_sys::FmuState as FmuStatePtr;

use super::FmuSlave;
use crate::slave::SlaveResult;

/// An `fmi2FMUstate` pointer; only ever passed back to the FMU.
pub(super) struct StatePtr(FmuStatePtr);

// SAFETY: the pointer is never dereferenced by Rust; it is only handed to
// the owning instance's functions by FmuSlave under &mut self.
unsafe impl Send for StatePtr {}
// SAFETY: as above; a shared FmuState exposes nothing.
unsafe impl Sync for StatePtr {}

/// The states of one instance whose handles were dropped, to be freed by
/// the instance (the FMU needs the instance for fmi2FreeFMUstate).
#[derive(Default)]
pub(super) struct StateRegistry {
    /// The instance is gone: fmi2FreeInstance freed every state.
    closed: AtomicBool,
    pending_free: Mutex<Vec<StatePtr>>,
}

impl StateRegistry {
    /// The instance is being freed; states dropped later need no freeing.
    pub(super) fn close(&self) {
        self.closed.store(true, Ordering::Release);
    }

    fn take_pending(&self) -> Vec<StatePtr> {
        std::mem::take(&mut *self.pending_free.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

/// A saved FMU state of one [`FmuSlave`] (fmi2GetFMUstate). Dropping it
/// frees it at its instance's next state call; freeing the instance frees
/// it too.
pub struct FmuState {
    ptr: Option<StatePtr>,
    owner: Arc<StateRegistry>,
}

impl std::fmt::Debug for FmuState {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuState")
            .field("live", &self.ptr.is_some())
            .finish()
    }
}

impl Drop for FmuState {
    fn drop(&mut self) {
        if let Some(p) = self.ptr.take()
            && !self.owner.closed.load(Ordering::Acquire)
        {
            self.owner
                .pending_free
                .lock()
                .unwrap_or_else(|e| e.into_inner())
                .push(p);
        }
    }
}

impl FmuSlave {
    /// The pointer of `state`, if it is a live state of this instance.
    fn own_state(&self, call: &str, state: &FmuState) -> SlaveResult<FmuStatePtr> {
        match &state.ptr {
            Some(p) if Arc::ptr_eq(&state.owner, &self.states) => Ok(p.0),
            Some(_) => Err(self.refuse(call, "the state belongs to another instance")),
            None => Err(self.refuse(call, "the state was already freed")),
        }
    }

    fn wrap_state(&self, call: &str, ptr: FmuStatePtr) -> SlaveResult<FmuState> {
        if ptr.is_null() {
            return Err(self.refuse(call, "returned OK but no state (NULL)"));
        }
        Ok(FmuState {
            ptr: Some(StatePtr(ptr)),
            owner: Arc::clone(&self.states),
        })
    }

    /// Free the states whose handles were dropped since the last call
    /// (quietly: a state that fails to free leaks, the run goes on).
    pub(super) fn free_dropped_states(&mut self) {
        for p in self.states.take_pending() {
            let mut ptr = p.0;
            // SAFETY: ptr came from this instance's fmi2GetFMUstate or
            // fmi2DeSerializeFMUstate and its handle is gone, so it is freed
            // once. (After fmi2Fatal `call` refuses without calling.)
            let _ = self.call("fmi2FreeFMUstate", |c, f| unsafe {
                (f.free_fmu_state)(c, &mut ptr)
            });
        }
    }

    /// fmi2GetFMUstate: a copy of the instance's state, freed (with
    /// fmi2FreeFMUstate) when the handle drops, at the instance's next
    /// state call or when the instance is freed.
    pub fn get_fmu_state(&mut self) -> SlaveResult<FmuState> {
        const CALL: &str = "fmi2GetFMUstate";
        let can = self.cs().can_get_and_set_fmu_state;
        self.require(CALL, can, "canGetAndSetFMUstate")?;
        self.free_dropped_states();
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: a NULL *ptr asks the FMU for a new state.
        self.call(CALL, |c, f| unsafe { (f.get_fmu_state)(c, &mut ptr) })?;
        self.wrap_state(CALL, ptr)
    }

    /// fmi2GetFMUstate into an existing state (the FMU overwrites it in
    /// place, no new allocation).
    pub fn update_fmu_state(&mut self, state: &mut FmuState) -> SlaveResult<()> {
        const CALL: &str = "fmi2GetFMUstate";
        let can = self.cs().can_get_and_set_fmu_state;
        self.require(CALL, can, "canGetAndSetFMUstate")?;
        let mut ptr = self.own_state(CALL, state)?;
        // SAFETY: ptr is a live state of this instance; the FMU may update
        // it in place or replace it.
        let result = self.call(CALL, |c, f| unsafe { (f.get_fmu_state)(c, &mut ptr) });
        if !ptr.is_null() {
            state.ptr = Some(StatePtr(ptr));
        }
        result.map(drop)
    }

    /// fmi2SetFMUstate: roll the instance back (or forward) to `state`.
    pub fn set_fmu_state(&mut self, state: &FmuState) -> SlaveResult<()> {
        const CALL: &str = "fmi2SetFMUstate";
        let can = self.cs().can_get_and_set_fmu_state;
        self.require(CALL, can, "canGetAndSetFMUstate")?;
        let ptr = self.own_state(CALL, state)?;
        // SAFETY: ptr is a live state of this instance.
        self.call(CALL, |c, f| unsafe { (f.set_fmu_state)(c, ptr) })
            .map(drop)
    }

    /// fmi2FreeFMUstate now (dropping the handle frees it later).
    pub fn free_fmu_state(&mut self, mut state: FmuState) -> SlaveResult<()> {
        const CALL: &str = "fmi2FreeFMUstate";
        let mut ptr = self.own_state(CALL, &state)?;
        state.ptr = None;
        // SAFETY: ptr is a live state of this instance, freed exactly once
        // (the handle no longer holds it).
        self.call(CALL, |c, f| unsafe { (f.free_fmu_state)(c, &mut ptr) })
            .map(drop)
    }

    /// fmi2SerializedFMUstateSize + fmi2SerializeFMUstate.
    pub fn serialize_fmu_state(&mut self, state: &FmuState) -> SlaveResult<Vec<u8>> {
        const CALL: &str = "fmi2SerializeFMUstate";
        let can = self.cs().can_serialize_fmu_state;
        self.require(CALL, can, "canSerializeFMUstate")?;
        let ptr = self.own_state(CALL, state)?;
        let mut size = 0usize;
        // SAFETY: ptr is a live state of this instance, size a valid out
        // pointer.
        self.call("fmi2SerializedFMUstateSize", |c, f| unsafe {
            (f.serialized_fmu_state_size)(c, ptr, &mut size)
        })?;
        let mut bytes = vec![0u8; size];
        // SAFETY: bytes holds `size` bytes as the FMU asked; ptr is a live
        // state of this instance.
        self.call(CALL, |c, f| unsafe {
            (f.serialize_fmu_state)(c, ptr, bytes.as_mut_ptr().cast(), size)
        })?;
        Ok(bytes)
    }

    /// fmi2DeSerializeFMUstate: a state from bytes of
    /// [`FmuSlave::serialize_fmu_state`] (of this FMU, maybe another
    /// instance or process).
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> SlaveResult<FmuState> {
        const CALL: &str = "fmi2DeSerializeFMUstate";
        let can = self.cs().can_serialize_fmu_state;
        self.require(CALL, can, "canSerializeFMUstate")?;
        self.free_dropped_states();
        let mut ptr: FmuStatePtr = std::ptr::null_mut();
        // SAFETY: bytes is readable for its length; a NULL *ptr asks for a
        // new state.
        self.call(CALL, |c, f| unsafe {
            (f.deserialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut ptr)
        })?;
        self.wrap_state(CALL, ptr)
    }
}
