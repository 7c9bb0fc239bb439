//! LPBUS for the LPMS-B2 IMUs: codec, serial transport, emulator.
