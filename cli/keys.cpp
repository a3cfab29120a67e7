// `skein keys DIR --scenario FILE`: the swarm's DDS Security credentials, made with the
// openssl command (docs/security.md, "PKI"). Two CAs (identity, permissions) with EC P-256
// keys, one identity per process (vehicle-<id>, monitor) issued by the identity CA, the
// governance and one permissions document per identity (security.hpp's grants), signed
// by the permissions CA. Keys are written 0600, the CA keys into DIR/ca-private (0700),
// which is never deployed to a vehicle. Nothing secret is printed.
#include "keys.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <iostream>

#include "launch.hpp"
#include "skein/dds/security.hpp"
#include "skein/process/process.hpp"

extern char** environ;

namespace skein::cli {
namespace {

namespace fs = std::filesystem;

struct Failed {
  std::string what;
};

/// Runs openssl with args (no shell); its output goes to log, shown when it fails.
void openssl(const std::vector<std::string>& args, const std::string& log) {
  std::vector<char*> argv;
  std::string prog = "openssl";
  argv.push_back(prog.data());
  std::vector<std::string> copy = args;
  for (auto& a : copy) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0600);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, "openssl", &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw Failed{"cannot run openssl (is it installed?): " + std::string(std::strerror(rc))};
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::ifstream in(log);
    std::string out((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    throw Failed{"openssl " + args.front() + " failed: " + out};
  }
}

void write_file(const fs::path& p, const std::string& text, fs::perms mode) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw Failed{"cannot write " + p.string()};
  fs::permissions(p, mode);
}

const fs::perms kPublic = fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read | fs::perms::others_read;
const fs::perms kSecret = fs::perms::owner_read | fs::perms::owner_write;

void make(const skein::Scenario& sc, const fs::path& dir, int days) {
  const fs::path priv = dir / "ca-private", log = priv / "openssl.log";
  fs::create_directories(priv);
  fs::permissions(priv, fs::perms::owner_all);
  const std::string d = std::to_string(days);
  const std::vector<std::string> ec = {"-newkey", "ec", "-pkeyopt", "ec_paramgen_curve:prime256v1", "-nodes"};
  const std::string org = "/O=skein/OU=" + sc.name;
  auto ca = [&](const std::string& name, const std::string& cn) {
    std::vector<std::string> a = {"req", "-x509"};
    a.insert(a.end(), ec.begin(), ec.end());
    a.insert(a.end(), {"-keyout", (priv / (name + ".key")).string(), "-out", (dir / (name + ".pem")).string(), "-days", d,
                       "-subj", org + "/CN=" + cn});
    openssl(a, log.string());
    fs::permissions(priv / (name + ".key"), kSecret);
    fs::permissions(dir / (name + ".pem"), kPublic);
  };
  ca("identity_ca", "identity CA");
  ca("permissions_ca", "permissions CA");
  const auto sign = [&](const fs::path& xml) {
    fs::path p7s = xml;
    p7s.replace_extension(".p7s");
    openssl({"smime", "-sign", "-text", "-in", xml.string(), "-out", p7s.string(), "-signer",
             (dir / "permissions_ca.pem").string(), "-inkey", (priv / "permissions_ca.key").string()},
            log.string());
    fs::permissions(p7s, kPublic);
  };
  write_file(dir / "governance.xml", dds::governance_xml(), kPublic);
  sign(dir / "governance.xml");

  const std::int64_t now = static_cast<std::int64_t>(std::time(nullptr));
  std::int64_t serial = now * 1000;  // distinct serials within one CA, increasing across runs
  for (const dds::Grant& g : dds::grants_for(sc)) {
    const fs::path own = dir / g.name;
    fs::create_directories(own);
    fs::permissions(own, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec |
                             fs::perms::others_read | fs::perms::others_exec);
    std::vector<std::string> req = {"req"};
    req.insert(req.end(), ec.begin(), ec.end());
    req.insert(req.end(), {"-keyout", (own / "key.pem").string(), "-out", (priv / (g.name + ".csr")).string(), "-subj",
                           org + "/CN=" + g.name});
    openssl(req, log.string());
    fs::permissions(own / "key.pem", kSecret);
    openssl({"x509", "-req", "-in", (priv / (g.name + ".csr")).string(), "-CA", (dir / "identity_ca.pem").string(),
             "-CAkey", (priv / "identity_ca.key").string(), "-set_serial", std::to_string(++serial), "-days", d,
             "-out", (own / "cert.pem").string()},
            log.string());
    fs::remove(priv / (g.name + ".csr"));
    fs::permissions(own / "cert.pem", kPublic);
    // The subject as the plugins compare it: the certificate's own, in RFC 2253 order.
    const std::string subject = "CN=" + g.name + ",OU=" + sc.name + ",O=skein";
    write_file(own / "permissions.xml", dds::permissions_xml(g, subject, now - 60, now + 86400LL * days), kPublic);
    sign(own / "permissions.xml");
  }
  fs::remove(log);
}

}  // namespace

int make_keys(const std::string& dir, const std::string& scenario, int days, bool force) {
  const std::optional<skein::Scenario> sc = load_or_report(scenario);
  if (!sc) return process::kExitBadInput;
  std::error_code ec;
  if (fs::exists(dir, ec) && !fs::is_empty(dir, ec)) {
    if (!force || !fs::exists(fs::path(dir) / "ca-private", ec)) {
      std::cerr << "error: " << dir << " is not empty"
                << (force ? " and holds no skein keys (no ca-private/): refusing to clear it" : ": pass --force to replace the keys in it")
                << "\n";
      return process::kExitBadInput;
    }
    fs::remove_all(dir, ec);
  }
  const mode_t old = umask(077);  // nothing is ever readable by others while it is written
  try {
    fs::create_directories(dir);
    fs::permissions(dir, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                             fs::perms::others_exec);
    make(*sc, dir, days);
  } catch (const Failed& f) {
    umask(old);
    std::cerr << "error: skein keys: " << f.what << "\n";
    fs::remove_all(dir, ec);  // half a PKI is none
    return process::kExitError;
  } catch (const fs::filesystem_error& e) {
    umask(old);
    std::cerr << "error: skein keys: " << e.what() << "\n";
    fs::remove_all(dir, ec);
    return process::kExitError;
  }
  umask(old);
  return check_keys(dir, scenario, true);
}

int check_keys(const std::string& dir, const std::string& scenario, bool quiet) {
  const std::optional<skein::Scenario> sc = load_or_report(scenario);
  if (!sc) return process::kExitBadInput;
  int status = 0;
  for (const dds::Grant& g : dds::grants_for(*sc)) {
    dds::Credentials c;
    const std::string e = dds::load_credentials(dir, g.name, &c);
    if (!e.empty()) {
      std::cerr << "error: " << e << "\n";
      status = process::kExitBadInput;
    } else if (!quiet) {
      std::cout << g.name << ": ok\n";
    }
  }
  if (status == 0 && quiet)
    std::cout << dir << ": credentials for " << dds::grants_for(*sc).size() << " processes of " << sc->name
              << " (vehicles and monitor), checked\n";
  return status;
}

}  // namespace skein::cli
