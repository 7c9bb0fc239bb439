//! The AD/DA board, drive output, watchdog and GPIO lines.
