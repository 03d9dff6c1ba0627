#pragma once
// The output file's HDF5 file driver: POSIX I/O like HDF5's sec2, with a redo journal that
// makes every flush atomic (docs/reliability.md, "The output on disk").
//
// The bytes the last flush left in the file (the "committed" part) are never overwritten in
// place until the next flush is complete in the journal: writes into that part are held in
// memory, writes past it (new chunks, new metadata at the end) go to the file at once, where
// no committed structure refers to them. A flush (H5Fflush, H5Fclose) then writes the held
// bytes to `<file>.journal` with a checksum, applies them to the file, and empties the
// journal. A process killed at any moment leaves either the previous flush's file (the
// journal incomplete: ignored) or a complete journal that recover() applies.
//
// A durable flush (flush(file, true), for the flushes that go with a checkpoint) also fsyncs:
// the new data before the journal, the journal before it is applied, the file after.
#include <hdf5.h>

#include <filesystem>
#include <string>

namespace modmd::journal {

// A file access property list (caller closes it) that uses the journaled driver.
hid_t fapl();

// `<file>.journal`.
std::filesystem::path journal_path(const std::filesystem::path& file);

// Applies a complete journal that a killed process left next to `file` and removes the journal
// (an incomplete or empty one is removed without touching the file). Returns whether bytes
// were applied; throws RunError naming the file when the journal cannot be applied. Until
// then the driver does not open the file.
bool recover(const std::filesystem::path& file);

// H5Fflush of `file`; with `durable` and the file opened with fapl(), also fsynced.
herr_t flush(hid_t file, bool durable);

// The system's reason (strerror) for the last failed system call of the driver on `file`
// (e.g. "No space left on device"), or "" when the driver saw none since the file was opened.
std::string failure_reason(const std::filesystem::path& file);

}  // namespace modmd::journal
