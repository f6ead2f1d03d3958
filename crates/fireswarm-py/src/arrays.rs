//! Actions in from Python as any real-valued array of the right shape: float32 from a
//! PyTorch policy, integers, booleans, strided views, nested lists — converted to the
//! environment's float64 as `numpy.asarray(x, dtype=float64)` would, the way the PettingZoo
//! wrapper converts its dicts. Only what is not a real number is refused here (complex,
//! strings, objects); shapes and non-finite values are the caller's and the environment's
//! to refuse, with the agent and component named.

use numpy::{AllowTypeChange, PyArrayDescrMethods, PyArrayLikeDyn, PyUntypedArray, PyUntypedArrayMethods};
use pyo3::{exceptions::PyTypeError, prelude::*};

/// Dtype kinds that convert to float64 without losing meaning: bool, signed and unsigned
/// integers, floats.
const REAL_KINDS: &[u8] = b"biuf";

/// `ob` as a read-only float64 array of any shape (the caller checks it: a wrong one is then
/// named with the shape expected); `what` names it in errors.
pub fn real_array<'py>(
    ob: &Bound<'py, PyAny>,
    what: &str,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    if let Ok(array) = ob.cast::<PyUntypedArray>() {
        let kind = array.dtype().kind();
        if !REAL_KINDS.contains(&kind) {
            return Err(PyTypeError::new_err(format!(
                "{what}: expected a real-valued array (bool, integer or float), got dtype {}",
                array.dtype()
            )));
        }
    }
    ob.extract()
        .map_err(|e: PyErr| PyTypeError::new_err(format!("{what}: expected an array of real numbers: {e}")))
}
