//! exocosim: an FMI 2.0/3.0 co-simulation master.
//!
//! Layered like libcosim: [`model_description`] and [`instance`] are the model layer
//! (what an FMU is and how it is driven); the import layer loads `.fmu` archives; the
//! system layer reads SSP descriptions; algorithms step a system; observers record it.

pub mod import;
pub mod instance;
pub mod model_description;

// system layer (SSP, algorithms, execution, observers, inspection)
pub mod algorithm;
pub mod execution;
pub mod inspect;
pub mod observer;
pub mod proxy;
pub mod realtime;
pub mod scenario;
pub mod ssp;
pub mod system;
