#include "journal_vfd.hpp"

#include <fcntl.h>
#include <signal.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cerrno>
#include <cstdlib>
#include <cstdint>
#include <cstring>
#include <iterator>
#include <map>
#include <new>
#include <string>
#include <vector>

#include "checksum.hpp"
#include "fsync.hpp"
#include "modmd/error.hpp"

// The driver interface (H5FD_class_t) changed in HDF5 1.13; this driver is written against the
// 1.10 / 1.12 one (Debian 12 ships 1.10.8).
#if H5_VERSION_GE(1, 13, 0)
#error "core/src/journal_vfd.cpp implements the HDF5 1.10/1.12 file driver interface (H5FD_class_t)"
#endif

namespace modmd::journal {

namespace {

using Bytes = std::vector<unsigned char>;

constexpr char kMagic[8] = {'M', 'O', 'D', 'M', 'D', 'J', '0', '1'};
constexpr char kEnd[8] = {'M', 'O', 'D', 'M', 'D', 'E', 'N', 'D'};

bool pwrite_all(int fd, const unsigned char* p, std::size_t n, off_t at) {
  while (n > 0) {
    const ssize_t w = ::pwrite(fd, p, n, at);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<std::size_t>(w);
    at += w;
  }
  return true;
}

// Reads up to n bytes at `at`; what lies past the end of the file reads as zeros.
bool pread_zero(int fd, unsigned char* p, std::size_t n, off_t at) {
  while (n > 0) {
    const ssize_t r = ::pread(fd, p, n, at);
    if (r < 0 && errno == EINTR) continue;
    if (r < 0) return false;
    if (r == 0) {
      std::memset(p, 0, n);
      return true;
    }
    p += r;
    n -= static_cast<std::size_t>(r);
    at += r;
  }
  return true;
}

// A journal: the file's size after the flush and the extents to write (address, bytes).
struct Journal {
  std::uint64_t size = 0;
  std::map<std::uint64_t, Bytes> extents;
};

// The journal of the held extents as pieces to write (header, per extent its address and length
// and its bytes, checksum and end mark), pointing into `extents` and `words`.
std::vector<iovec> encode(const std::map<std::uint64_t, Bytes>& extents, std::uint64_t size,
                          std::vector<std::uint64_t>& words) {
  words.assign(3 + 2 * extents.size() + 1, 0);
  std::uint64_t* w = words.data();
  std::memcpy(&w[0], kMagic, 8);
  w[1] = size;
  w[2] = extents.size();
  std::vector<iovec> v;
  v.reserve(2 * extents.size() + 3);
  Checksum c;
  auto piece = [&](const void* p, std::size_t n) {
    v.push_back({const_cast<void*>(p), n});
    c.add(static_cast<const unsigned char*>(p), n);
  };
  piece(w, 24);
  std::size_t k = 3;
  for (const auto& [at, bytes] : extents) {
    w[k] = at;
    w[k + 1] = bytes.size();
    piece(&w[k], 16);
    piece(bytes.data(), bytes.size());
    k += 2;
  }
  w[k] = c.value();
  v.push_back({&w[k], 8});
  v.push_back({const_cast<char*>(kEnd), 8});
  return v;
}

// Writes the pieces from byte 0 on, at most `limit` bytes (the kill hook's half journal).
bool pwritev_all(int fd, std::vector<iovec> v, std::size_t limit = SIZE_MAX) {
  std::size_t keep = 0;
  for (std::size_t sum = 0; keep < v.size() && sum < limit; ++keep) {
    v[keep].iov_len = std::min(v[keep].iov_len, limit - sum);
    sum += v[keep].iov_len;
  }
  v.resize(keep);
  off_t at = 0;
  std::size_t i = 0;
  while (i < v.size()) {
    const int cnt = static_cast<int>(std::min<std::size_t>(v.size() - i, IOV_MAX));
    const ssize_t w = ::pwritev(fd, &v[i], cnt, at);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    at += w;
    for (std::size_t left = static_cast<std::size_t>(w); left > 0;) {  // skip what was written
      if (left >= v[i].iov_len) {
        left -= v[i].iov_len;
        ++i;
      } else {
        v[i].iov_base = static_cast<char*>(v[i].iov_base) + left;
        v[i].iov_len -= left;
        left = 0;
      }
    }
  }
  return true;
}

// A complete, intact journal, or false (empty, cut short by a kill, or not a journal).
bool decode(const Bytes& b, Journal& j) {
  if (b.size() < 8 + 16 + 16 || std::memcmp(b.data(), kMagic, 8) != 0) return false;
  const std::size_t body = b.size() - 16;
  Checksum c;
  c.add(b.data(), body);
  if (std::memcmp(b.data() + body + 8, kEnd, 8) != 0 || get64(b.data() + body) != c.value()) return false;
  j.size = get64(b.data() + 8);
  const std::uint64_t n = get64(b.data() + 16);
  std::size_t at = 24;
  for (std::uint64_t k = 0; k < n; ++k) {
    if (at + 16 > body) return false;
    const std::uint64_t addr = get64(b.data() + at), len = get64(b.data() + at + 8);
    at += 16;
    if (len > body - at) return false;
    j.extents[addr].assign(b.begin() + static_cast<std::ptrdiff_t>(at),
                           b.begin() + static_cast<std::ptrdiff_t>(at + len));
    at += len;
  }
  return at == body;
}

bool read_whole(const std::filesystem::path& p, Bytes& out) {
  const int fd = ::open(p.c_str(), O_RDONLY);
  if (fd < 0) return false;
  struct stat st {};
  bool ok = ::fstat(fd, &st) == 0;
  if (ok) {
    out.resize(static_cast<std::size_t>(st.st_size));
    ok = pread_zero(fd, out.data(), out.size(), 0);
  }
  ::close(fd);
  return ok;
}

// A journal's extents into the file (the flush, and recover() after a kill).
bool write_extents(int fd, const std::map<std::uint64_t, Bytes>& extents) {
  for (const auto& [at, bytes] : extents)
    if (!pwrite_all(fd, bytes.data(), bytes.size(), static_cast<off_t>(at))) return false;
  return true;
}

// ---- a test hook: MODMD_TEST_KILL_IN_FLUSH="<point>:<k>" ----
// kills the process (SIGKILL) inside the k-th flush that writes a journal, at one of the
// points a real kill can hit: "journal" (half the journal written), "applying" (the journal
// complete, the bytes it replaces torn: overwritten with junk, the worst a kill or a crash of
// the machine while applying can leave), "applied" (all applied, the journal not yet emptied).
// tests/reliability/check_reliability.py replays each one; unset, it costs one branch per flush.
enum class KillAt { none, journal, applying, applied };
struct KillHook {
  KillAt at = KillAt::none;
  long flush = 0;
  long seen = 0;
};
KillHook& kill_hook() {
  static KillHook h = [] {
    KillHook k;
    const char* e = std::getenv("MODMD_TEST_KILL_IN_FLUSH");
    if (!e) return k;
    const std::string v = e;
    const auto colon = v.find(':');
    const std::string point = v.substr(0, colon);
    k.at = point == "journal" ? KillAt::journal : point == "applying" ? KillAt::applying
           : point == "applied" ? KillAt::applied : KillAt::none;
    k.flush = colon == std::string::npos ? 1 : std::atol(v.c_str() + colon + 1);
    return k;
  }();
  return h;
}
void maybe_kill(KillAt here) {
  const KillHook& k = kill_hook();
  if (k.at == here && k.seen == k.flush) ::kill(::getpid(), SIGKILL);
}

// ---- the driver ----

// The last failed system call of the driver: the file and errno, for the writers' messages
// (failure_reason()). A file opened again under that name starts without one.
struct LastFailure {
  std::string file;
  int error = 0;
};
LastFailure& last_failure() {
  static LastFailure f;
  return f;
}
herr_t record_failure(const std::string& file, int error) {
  last_failure() = {file, error};
  return -1;
}

struct File {
  std::string name;
  int fd = -1;
  int jfd = -1;  // the journal, opened at the first flush that needs it
  std::string jname;  // the journal's path
  dev_t dev = 0;
  ino_t ino = 0;
  bool writable = false;
  bool durable = false;
  bool failed = false;  // a write failed (e.g. the disk is full): no later flush commits anything
  haddr_t eoa = 0;
  haddr_t eof = 0;        // the file's size as HDF5 sees it
  haddr_t committed = 0;  // [0, committed): the last flush's bytes, changed only through the journal
  haddr_t hole = 0;       // [hole, committed) was cut off by a truncate since: reads as zeros
  std::map<haddr_t, Bytes> held;  // writes into [0, committed) since the last flush, disjoint
};

// What HDF5 holds: its H5FD_t first (a standard-layout struct, so a pointer to it is a pointer to
// the Handle), then our file.
struct Handle {
  H5FD_t pub;
  File* file;
};
File* as_file(H5FD_t* f) { return reinterpret_cast<Handle*>(f)->file; }
const File* as_file(const H5FD_t* f) { return reinterpret_cast<const Handle*>(f)->file; }

// Puts [at, at + n) into the held extents, merging it with those it overlaps or touches. An
// extent that grows at its end grows in place (HDF5 writes metadata mostly in ascending runs).
void hold(File& f, haddr_t at, const unsigned char* p, std::size_t n) {
  auto it = f.held.upper_bound(at);
  if (it != f.held.begin() && std::prev(it)->first + std::prev(it)->second.size() >= at) --it;
  const auto first = it;
  haddr_t hi = at + n;
  while (it != f.held.end() && it->first <= hi) {
    hi = std::max<haddr_t>(hi, it->first + it->second.size());
    ++it;
  }
  if (first == it) {
    f.held.emplace_hint(it, at, Bytes(p, p + n));
    return;
  }
  // The extents [first, it) and the new bytes become one extent from lo: the first extent's
  // own bytes, grown in place, when it starts at or before the new ones; else a fresh one.
  const haddr_t lo = std::min<haddr_t>(at, first->first);
  const bool grow = first->first == lo;
  Bytes fresh;
  Bytes& m = grow ? first->second : fresh;
  if (m.size() < hi - lo) m.resize(static_cast<std::size_t>(hi - lo));
  const auto merged = grow ? std::next(first) : first;
  for (auto e = merged; e != it; ++e) std::memcpy(m.data() + (e->first - lo), e->second.data(), e->second.size());
  std::memcpy(m.data() + (at - lo), p, n);
  f.held.erase(merged, it);
  if (!grow) f.held.emplace(lo, std::move(fresh));
}

H5FD_t* open_file(const char* name, unsigned flags, hid_t /*fapl*/, haddr_t maxaddr);
herr_t close_file(H5FD_t* f);
int cmp_files(const H5FD_t* a, const H5FD_t* b);
herr_t query(const H5FD_t*, unsigned long* flags) {
  *flags = H5FD_FEAT_AGGREGATE_METADATA | H5FD_FEAT_ACCUMULATE_METADATA | H5FD_FEAT_DATA_SIEVE |
           H5FD_FEAT_AGGREGATE_SMALLDATA;
  return 0;
}
haddr_t get_eoa(const H5FD_t* f, H5FD_mem_t) { return as_file(f)->eoa; }
herr_t set_eoa(H5FD_t* f, H5FD_mem_t, haddr_t a) {
  as_file(f)->eoa = a;
  return 0;
}
haddr_t get_eof(const H5FD_t* f, H5FD_mem_t) { return as_file(f)->eof; }
herr_t get_handle(H5FD_t* f, hid_t, void** handle) {
  *handle = as_file(f);  // (flush(); nothing outside this file uses it)
  return 0;
}

herr_t read_file(H5FD_t* h, H5FD_mem_t, hid_t, haddr_t at, size_t n, void* buf) {
  File& f = *as_file(h);
  if (at == HADDR_UNDEF || at + n > f.eoa) return -1;
  auto* p = static_cast<unsigned char*>(buf);
  if (!pread_zero(f.fd, p, n, static_cast<off_t>(at))) return record_failure(f.name, errno);
  const haddr_t end = at + n;
  if (f.hole < f.committed && at < f.committed && end > f.hole) {
    const haddr_t lo = std::max(at, f.hole), hi = std::min(end, f.committed);
    std::memset(p + (lo - at), 0, static_cast<std::size_t>(hi - lo));
  }
  auto it = f.held.upper_bound(at);
  if (it != f.held.begin()) --it;
  for (; it != f.held.end() && it->first < end; ++it) {
    const haddr_t lo = std::max(at, it->first), hi = std::min<haddr_t>(end, it->first + it->second.size());
    if (lo < hi) std::memcpy(p + (lo - at), it->second.data() + (lo - it->first), static_cast<std::size_t>(hi - lo));
  }
  return 0;
}

herr_t write_file(H5FD_t* h, H5FD_mem_t, hid_t, haddr_t at, size_t n, const void* buf) {
  File& f = *as_file(h);
  if (!f.writable || at == HADDR_UNDEF || at + n > f.eoa) return -1;
  const auto* p = static_cast<const unsigned char*>(buf);
  const haddr_t end = at + n;
  try {
    if (at < f.committed) {  // the committed part: held until the flush
      const haddr_t cut = std::min(end, f.committed);
      hold(f, at, p, static_cast<std::size_t>(cut - at));
      p += cut - at;
      at = cut;
    }
  } catch (const std::bad_alloc&) {
    f.failed = true;
    return record_failure(f.name, ENOMEM);
  }
  if (at < end) {
    if (!pwrite_all(f.fd, p, static_cast<std::size_t>(end - at), static_cast<off_t>(at))) {
      f.failed = true;  // the metadata HDF5 still holds would refer to bytes that are not there
      return record_failure(f.name, errno);
    }
  }
  f.eof = std::max(f.eof, end);
  return 0;
}

// HDF5 truncates the file to its allocated size at every flush (before the flush callback).
herr_t truncate_file(H5FD_t* h, hid_t, hbool_t) {
  File& f = *as_file(h);
  if (!f.writable || f.eoa == f.eof) return 0;
  // The committed part is cut only when the flush applies the journal (its size is in it);
  // past it the file follows at once.
  if (::ftruncate(f.fd, static_cast<off_t>(std::max(f.eoa, f.committed))) != 0) {
    f.failed = true;
    return record_failure(f.name, errno);
  }
  if (f.eoa < f.committed) f.hole = std::min(f.hole, f.eoa);
  f.eof = f.eoa;
  return 0;
}

// The journal written and synced (opened at the first flush that needs one); on a failed write
// it is cut to nothing, so the file still is the last flush's.
herr_t write_journal(File& f, const std::vector<iovec>& journal) {
  if (f.jfd < 0) {
    f.jfd = ::open(f.jname.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (f.jfd < 0) return record_failure(f.name, errno);
    if (f.durable) fsync_directory_of(f.jname);
  }
  KillHook& hook = kill_hook();
  if (hook.at != KillAt::none) {
    ++hook.seen;
    if (hook.at == KillAt::journal && hook.seen == hook.flush) {
      std::size_t bytes = 0;
      for (const iovec& v : journal) bytes += v.iov_len;
      (void)pwritev_all(f.jfd, journal, bytes / 2);
      maybe_kill(KillAt::journal);
    }
  }
  if (!pwritev_all(f.jfd, journal) || (f.durable && ::fdatasync(f.jfd) != 0)) {
    const int error = errno;
    (void)::ftruncate(f.jfd, 0);  // an incomplete journal: the file still is the last flush's
    return record_failure(f.name, error);
  }
  return 0;
}

// The held bytes into the file after a complete journal. From here a kill leaves a complete
// journal that recover() applies again (idempotent); a failed write leaves it for recover() as
// well, and nothing more is committed.
herr_t apply_journal(File& f) {
  const auto fail = [&f] {
    f.failed = true;
    return record_failure(f.name, errno);
  };
  const KillHook& hook = kill_hook();
  if (hook.at == KillAt::applying && hook.seen == hook.flush) {  // the worst partial update: torn
    for (const auto& [at, bytes] : f.held) {
      const Bytes junk(bytes.size(), 0xA5);
      (void)pwrite_all(f.fd, junk.data(), junk.size(), static_cast<off_t>(at));
    }
    maybe_kill(KillAt::applying);
  }
  if (!write_extents(f.fd, f.held)) return fail();
  // (the file on disk is max(eof, committed) long: longer only after a truncate into the committed part)
  if (f.eof < f.committed && ::ftruncate(f.fd, static_cast<off_t>(f.eof)) != 0) return fail();
  if (f.durable && ::fdatasync(f.fd) != 0) return fail();
  maybe_kill(KillAt::applied);
  if (::ftruncate(f.jfd, 0) != 0) return fail();
  return 0;
}

// The commit: held bytes into the journal, the journal into the file.
herr_t flush_file(H5FD_t* h, hid_t, hbool_t) {
  File& f = *as_file(h);
  if (!f.writable) return 0;
  if (f.failed) return -1;  // the file stays the last good flush's
  if (f.held.empty() && f.hole >= f.committed && f.eof >= f.committed) {  // only new bytes past the committed part
    if (f.durable && ::fdatasync(f.fd) != 0) return record_failure(f.name, errno);
    f.committed = f.hole = f.eof;
    return 0;
  }
  std::vector<std::uint64_t> words;  // (the journal's header words: the pieces point into them)
  std::vector<iovec> journal;
  try {
    journal = encode(f.held, f.eof, words);
  } catch (const std::bad_alloc&) {
    return record_failure(f.name, ENOMEM);
  }
  // the new bytes the journal's metadata refers to reach the disk before the journal
  if (f.durable && ::fdatasync(f.fd) != 0) return record_failure(f.name, errno);
  if (const herr_t r = write_journal(f, journal); r != 0) return r;
  if (const herr_t r = apply_journal(f); r != 0) return r;
  f.held.clear();
  f.committed = f.hole = f.eof;
  return 0;
}

const H5FD_class_t kClass = {
    "modmd-journal",                      // name
    static_cast<haddr_t>(INT64_MAX),      // maxaddr
    H5F_CLOSE_WEAK,                       // fc_degree
    nullptr,                              // terminate
    nullptr, nullptr, nullptr,            // sb_size, sb_encode, sb_decode
    0, nullptr, nullptr, nullptr,         // fapl_size, fapl_get, fapl_copy, fapl_free
    0, nullptr, nullptr,                  // dxpl_size, dxpl_copy, dxpl_free
    open_file, close_file, cmp_files, query,
    nullptr,                              // get_type_map
    nullptr, nullptr,                     // alloc, free
    get_eoa, set_eoa, get_eof, get_handle,
    read_file, write_file, flush_file, truncate_file,
    nullptr, nullptr,                     // lock, unlock
    H5FD_FLMAP_DICHOTOMY,
};

hid_t driver_id() {
  static const hid_t id = H5FDregister(&kClass);
  return id;
}

H5FD_t* open_file(const char* name, unsigned flags, hid_t, haddr_t maxaddr) {
  if (!name || !*name || maxaddr == 0 || maxaddr == HADDR_UNDEF || maxaddr > static_cast<haddr_t>(INT64_MAX))
    return nullptr;
  const bool rw = flags & H5F_ACC_RDWR;
  int o = rw ? O_RDWR : O_RDONLY;
  if (flags & H5F_ACC_TRUNC) o |= O_TRUNC;
  if (flags & H5F_ACC_CREAT) o |= O_CREAT;
  if (flags & H5F_ACC_EXCL) o |= O_EXCL;
  File* f = nullptr;
  try {
    f = new File{};
    f->name = name;
    f->jname = journal_path(name).string();
    if (last_failure().file == f->name) last_failure() = {};
    // An existing file with a complete journal is half-updated until recover() (--continue)
    // applies the journal: it is not opened. (A new file's old journal is removed below.)
    Bytes b;
    Journal j;
    if (!(flags & H5F_ACC_TRUNC) && read_whole(f->jname, b) && decode(b, j)) {
      delete f;
      return nullptr;
    }
    f->fd = ::open(name, o | O_CLOEXEC, 0666);
    if (f->fd < 0) {
      record_failure(f->name, errno);
      delete f;
      return nullptr;
    }
    struct stat st {};
    if (::fstat(f->fd, &st) != 0) {
      ::close(f->fd);
      delete f;
      return nullptr;
    }
    if (flags & H5F_ACC_TRUNC) ::unlink(f->jname.c_str());
    f->dev = st.st_dev;
    f->ino = st.st_ino;
    f->writable = rw;
    f->eof = f->committed = f->hole = static_cast<haddr_t>(st.st_size);
    auto* h = new Handle{};
    h->file = f;
    return &h->pub;
  } catch (const std::exception&) {
    if (f && f->fd >= 0) ::close(f->fd);
    delete f;
    return nullptr;
  }
}

herr_t close_file(H5FD_t* h) {
  File* f = as_file(h);
  delete reinterpret_cast<Handle*>(h);
  bool ok = true;
  if (f->jfd >= 0) {
    struct stat st {};
    // an empty journal goes; one left complete by a failed flush stays for recover()
    if (::fstat(f->jfd, &st) == 0 && st.st_size == 0) ::unlink(f->jname.c_str());
    ok = ::close(f->jfd) == 0;
  }
  ok = ::close(f->fd) == 0 && ok;
  delete f;
  return ok ? 0 : -1;
}

int cmp_files(const H5FD_t* a, const H5FD_t* b) {
  const File &x = *as_file(a), &y = *as_file(b);
  if (x.dev != y.dev) return x.dev < y.dev ? -1 : 1;
  if (x.ino != y.ino) return x.ino < y.ino ? -1 : 1;
  return 0;
}

}  // namespace

hid_t fapl() {
  const hid_t p = H5Pcreate(H5P_FILE_ACCESS);
  const hid_t id = driver_id();
  if (p < 0 || id < 0 || H5Pset_driver(p, id, nullptr) < 0) {
    if (p >= 0) H5Pclose(p);
    throw RunError("HDF5: cannot set up the journaled file driver");
  }
  return p;
}

std::filesystem::path journal_path(const std::filesystem::path& file) { return file.string() + ".journal"; }

std::string failure_reason(const std::filesystem::path& file) {
  const LastFailure& l = last_failure();
  return l.error != 0 && l.file == file.string() ? std::strerror(l.error) : "";
}

bool recover(const std::filesystem::path& file) {
  const std::filesystem::path jp = journal_path(file);
  Bytes b;
  if (!read_whole(jp, b)) return false;  // no journal
  Journal j;
  bool applied = false;
  if (decode(b, j)) {
    const int fd = ::open(file.c_str(), O_RDWR | O_CLOEXEC);
    const bool ok = fd >= 0 && write_extents(fd, j.extents) && ::ftruncate(fd, static_cast<off_t>(j.size)) == 0 &&
                    ::fsync(fd) == 0;
    if (fd >= 0) ::close(fd);
    if (!ok)
      throw RunError(fmt::format("{}: cannot apply the journal {} that a stopped run left (the file or its directory "
                                 "not writable?); the file is incomplete until it is applied",
                                 file.string(), jp.string()));
    applied = true;
  }
  ::unlink(jp.c_str());
  fsync_directory_of(jp);
  return applied;
}

herr_t flush(hid_t file, bool durable) {
  if (!durable) return H5Fflush(file, H5F_SCOPE_GLOBAL);
  void* h = nullptr;
  const hid_t fa = H5Fget_access_plist(file);
  const bool ours = fa >= 0 && H5Pget_driver(fa) == driver_id();
  if (fa >= 0) H5Pclose(fa);
  File* f = ours && H5Fget_vfd_handle(file, H5P_DEFAULT, &h) >= 0 ? static_cast<File*>(h) : nullptr;
  if (f) f->durable = true;
  const herr_t r = H5Fflush(file, H5F_SCOPE_GLOBAL);
  if (f) f->durable = false;
  return r;
}

}  // namespace modmd::journal
