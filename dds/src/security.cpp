#include "skein/dds/security.hpp"

#include "skein/dds/qos.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <ctime>
#include <memory>
#include <sstream>
#include <vector>

#include <openssl/bio.h>
#include <openssl/err.h>
#include <openssl/pem.h>
#include <openssl/pkcs7.h>
#include <openssl/x509.h>
#include <openssl/x509_vfy.h>

namespace skein::dds {
namespace {

template <class T, void (*F)(T*)>
struct Free {
  void operator()(T* p) const { F(p); }
};
using X509Ptr = std::unique_ptr<X509, Free<X509, X509_free>>;
using KeyPtr = std::unique_ptr<EVP_PKEY, Free<EVP_PKEY, EVP_PKEY_free>>;
using BioPtr = std::unique_ptr<BIO, Free<BIO, BIO_free_all>>;
using Pkcs7Ptr = std::unique_ptr<PKCS7, Free<PKCS7, PKCS7_free>>;
using StorePtr = std::unique_ptr<X509_STORE, Free<X509_STORE, X509_STORE_free>>;

/// Thrown with "FILE: reason"; check_credentials turns it into its answer.
struct Bad {
  std::string what;
};

std::string openssl_error() {
  const unsigned long e = ERR_get_error();
  ERR_clear_error();
  if (e == 0) return "";
  char buf[256];
  ERR_error_string_n(e, buf, sizeof buf);
  return std::string(" (") + buf + ")";
}

BioPtr open_file(const std::string& path) {
  struct stat st{};
  if (stat(path.c_str(), &st) != 0) throw Bad{path + ": missing"};
  if (!S_ISREG(st.st_mode)) throw Bad{path + ": not a regular file"};
  BioPtr b(BIO_new_file(path.c_str(), "r"));
  if (!b) throw Bad{path + ": unreadable by this user" + openssl_error()};
  return b;
}

X509Ptr read_cert(const std::string& path) {
  BioPtr b = open_file(path);
  X509Ptr c(PEM_read_bio_X509(b.get(), nullptr, nullptr, nullptr));
  if (!c) throw Bad{path + ": not a PEM certificate" + openssl_error()};
  return c;
}

std::string time_text(const ASN1_TIME* t) {
  BioPtr b(BIO_new(BIO_s_mem()));
  ASN1_TIME_print(b.get(), t);
  char* data = nullptr;
  const long n = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

void check_dates(const std::string& path, const X509* c, std::int64_t now_s) {
  const time_t now = static_cast<time_t>(now_s);
  time_t t = now;
  if (X509_cmp_time(X509_get0_notBefore(c), &t) > 0)
    throw Bad{path + ": not valid before " + time_text(X509_get0_notBefore(c))};
  if (X509_cmp_time(X509_get0_notAfter(c), &t) < 0)
    throw Bad{path + ": expired on " + time_text(X509_get0_notAfter(c))};
}

std::string subject_of(const X509* c) {
  BioPtr b(BIO_new(BIO_s_mem()));
  X509_NAME_print_ex(b.get(), X509_get_subject_name(c), 0, XN_FLAG_RFC2253);
  char* data = nullptr;
  const long n = BIO_get_mem_data(b.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

/// "CN=a,O=b" and "O=b, CN=a" name the same subject: compared as sets of trimmed parts.
std::vector<std::string> name_parts(const std::string& dn) {
  std::vector<std::string> parts;
  std::stringstream s(dn);
  for (std::string p; std::getline(s, p, ',');) {
    const auto b = p.find_first_not_of(" \t\n"), e = p.find_last_not_of(" \t\n");
    if (b != std::string::npos) parts.push_back(p.substr(b, e - b + 1));
  }
  std::sort(parts.begin(), parts.end());
  return parts;
}

/// The signed document's text once its S/MIME signature verifies against ca.
std::string verified_document(const std::string& path, X509* ca) {
  BioPtr b = open_file(path);
  BIO* content = nullptr;
  Pkcs7Ptr p7(SMIME_read_PKCS7(b.get(), &content));
  BioPtr content_owner(content);
  if (!p7) throw Bad{path + ": not an S/MIME signed document" + openssl_error()};
  StorePtr store(X509_STORE_new());
  X509_STORE_add_cert(store.get(), ca);
  BioPtr out(BIO_new(BIO_s_mem()));
  if (PKCS7_verify(p7.get(), nullptr, store.get(), content, out.get(), PKCS7_TEXT) != 1)
    throw Bad{path + ": its signature does not verify against the permissions CA" + openssl_error()};
  char* data = nullptr;
  const long n = BIO_get_mem_data(out.get(), &data);
  return std::string(data, static_cast<std::size_t>(n));
}

std::string element(const std::string& doc, const std::string& tag) {
  const std::string open = "<" + tag + ">", close = "</" + tag + ">";
  const auto b = doc.find(open);
  const auto e = b == std::string::npos ? b : doc.find(close, b);
  return e == std::string::npos ? "" : doc.substr(b + open.size(), e - b - open.size());
}

/// Seconds since 1970 of "YYYY-MM-DDThh:mm:ss" (UTC), -1 when malformed.
std::int64_t xml_time(const std::string& s) {
  std::tm tm{};
  if (std::sscanf(s.c_str(), "%d-%d-%dT%d:%d:%d", &tm.tm_year, &tm.tm_mon, &tm.tm_mday, &tm.tm_hour, &tm.tm_min,
                  &tm.tm_sec) != 6)
    return -1;
  tm.tm_year -= 1900;
  tm.tm_mon -= 1;
  return static_cast<std::int64_t>(timegm(&tm));
}

/// Throws Bad for the first problem; scenario: when not empty, the certificate must also
/// have been made for it (its OU).
void check(const Credentials& c, std::int64_t now_s, const std::string& scenario) {
  const X509Ptr id_ca = read_cert(c.identity_ca), perm_ca = read_cert(c.permissions_ca);
  check_dates(c.identity_ca, id_ca.get(), now_s);
  check_dates(c.permissions_ca, perm_ca.get(), now_s);

  const X509Ptr cert = read_cert(c.certificate);
  check_dates(c.certificate, cert.get(), now_s);
  KeyPtr ca_key(X509_get_pubkey(id_ca.get()));
  if (!ca_key || X509_verify(cert.get(), ca_key.get()) != 1)
    throw Bad{c.certificate + ": not issued by " + c.identity_ca + openssl_error()};

  struct stat st{};
  BioPtr kb = open_file(c.private_key);
  stat(c.private_key.c_str(), &st);
  if (st.st_mode & (S_IRWXG | S_IRWXO)) {
    char mode[8];
    std::snprintf(mode, sizeof mode, "%04o", static_cast<unsigned>(st.st_mode & 07777));
    throw Bad{c.private_key + ": a private key readable by others (mode " + mode + "; chmod 600 it)"};
  }
  KeyPtr key(PEM_read_bio_PrivateKey(kb.get(), nullptr, nullptr, nullptr));
  if (!key) throw Bad{c.private_key + ": not a PEM private key (or one with a passphrase)" + openssl_error()};
  if (X509_check_private_key(cert.get(), key.get()) != 1)
    throw Bad{c.private_key + ": not the key of " + c.certificate + openssl_error()};

  verified_document(c.governance, perm_ca.get());
  const std::string perms = verified_document(c.permissions, perm_ca.get());
  const std::string subject = element(perms, "subject_name");
  if (name_parts(subject) != name_parts(subject_of(cert.get())))
    throw Bad{c.permissions + ": grants subject \"" + subject + "\", but " + c.certificate + " is \"" +
              subject_of(cert.get()) + "\""};
  const std::int64_t not_before = xml_time(element(perms, "not_before")), not_after = xml_time(element(perms, "not_after"));
  if (not_before < 0 || not_after < 0) throw Bad{c.permissions + ": its validity dates are malformed"};
  if (now_s < not_before) throw Bad{c.permissions + ": not valid before " + element(perms, "not_before")};
  if (now_s > not_after) throw Bad{c.permissions + ": expired on " + element(perms, "not_after")};
  if (scenario.empty()) return;
  const std::vector<std::string> parts = name_parts(subject_of(cert.get()));
  const auto ou = std::find_if(parts.begin(), parts.end(), [](const std::string& p) { return p.rfind("OU=", 0) == 0; });
  const std::string made_for = ou == parts.end() ? "" : ou->substr(3);
  if (made_for != scenario)
    throw Bad{c.certificate + ": made for scenario \"" + made_for + "\", not \"" + scenario +
              "\" (skein keys DIR --scenario FILE makes a swarm's keys)"};
}

std::string problem(const Credentials& c, std::int64_t now_s, const std::string& scenario) {
  try {
    check(c, now_s, scenario);
    return {};
  } catch (const Bad& b) {
    return b.what;
  }
}

std::string xml_time_text(std::int64_t t_s) {
  const time_t t = static_cast<time_t>(t_s);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

std::string topics_xml(const std::vector<std::string>& topics, const char* indent) {
  std::string out;
  for (const auto& t : topics) out += std::string(indent) + "<topic>" + t + "</topic>\n";
  return out;
}

// Every domain id a swarm may be given (--domain 0..230): the credentials bind what each
// identity may do, not where the swarm flies.
constexpr const char* kDomains = "<domains><id_range><min>0</min><max>230</max></id_range></domains>";

}  // namespace

std::vector<Grant> grants_for(const skein::Scenario& sc) {
  // The scenario's naming, not this process's: skein keys makes credentials for any swarm.
  const Naming n = naming_of(sc);
  std::vector<Grant> out;
  for (const auto& v : sc.vehicles) {
    const bool may_lead = sc.may_lead(v.id);
    Grant g{vehicle_identity(v.id), {state_topic(v.id, n), presence_topic(n)},
            {state_topics(n), presence_topic(n), mission_topic(n), may_lead ? ref_topics(n) : ref_topic(v.id, n), trajectory_topic(n)}};
    if (may_lead) g.publish.insert(g.publish.end(), {mission_topic(n), ref_topics(n), trajectory_topic(n)});
    out.push_back(std::move(g));
  }
  out.push_back(Grant{"monitor", {presence_topic(n)}, {all_topics(n)}});
  return out;
}

std::string governance_xml() {
  return std::string(R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- skein's domain governance (skein keys; docs/security.md). Signed by the permissions CA. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      )") + kDomains + R"(
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
)";
}

std::string permissions_xml(const Grant& g, const std::string& subject, std::int64_t from_s, std::int64_t to_s) {
  return std::string(R"(<?xml version="1.0" encoding="UTF-8"?>
<!-- The permissions of )") + g.name + R"( (skein keys; docs/security.md). Signed by the permissions CA. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-Security/20170801/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name=")" + g.name + R"(">
      <subject_name>)" + subject + R"(</subject_name>
      <validity>
        <not_before>)" + xml_time_text(from_s) + R"(</not_before>
        <not_after>)" + xml_time_text(to_s) + R"(</not_after>
      </validity>
      <allow_rule>
        )" + kDomains + R"(
        <publish>
          <topics>
)" + topics_xml(g.publish, "            ") + R"(          </topics>
        </publish>
        <subscribe>
          <topics>
)" + topics_xml(g.subscribe, "            ") + R"(          </topics>
        </subscribe>
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
)";
}

std::string vehicle_identity(int id) { return "vehicle-" + std::to_string(id); }

Credentials credentials_in(const std::string& dir, const std::string& name) {
  std::error_code ec;  // file: URIs are read by the plugins, from wherever the process runs
  const std::string d = std::filesystem::absolute(dir, ec).lexically_normal().string();
  const std::string own = d + "/" + name + "/";
  return Credentials{d + "/identity_ca.pem", d + "/permissions_ca.pem", d + "/governance.p7s",
                     own + "cert.pem",       own + "key.pem",           own + "permissions.p7s", name};
}

std::string check_credentials(const Credentials& c, std::int64_t now_s) { return problem(c, now_s, ""); }

std::string load_credentials(const std::string& dir, const std::string& name, Credentials* out,
                             const std::string& scenario) {
  *out = credentials_in(dir, name);
  return problem(*out, static_cast<std::int64_t>(std::time(nullptr)), scenario);
}

void apply_credentials(const Credentials& c, dds_qos_t* qos) {
  const auto file = [](const std::string& p) { return "file:" + p; };
  dds_qset_prop(qos, "dds.sec.auth.library.path", "dds_security_auth");
  dds_qset_prop(qos, "dds.sec.auth.library.init", "init_authentication");
  dds_qset_prop(qos, "dds.sec.auth.library.finalize", "finalize_authentication");
  dds_qset_prop(qos, "dds.sec.crypto.library.path", "dds_security_crypto");
  dds_qset_prop(qos, "dds.sec.crypto.library.init", "init_crypto");
  dds_qset_prop(qos, "dds.sec.crypto.library.finalize", "finalize_crypto");
  dds_qset_prop(qos, "dds.sec.access.library.path", "dds_security_ac");
  dds_qset_prop(qos, "dds.sec.access.library.init", "init_access_control");
  dds_qset_prop(qos, "dds.sec.access.library.finalize", "finalize_access_control");
  dds_qset_prop(qos, "dds.sec.auth.identity_ca", file(c.identity_ca).c_str());
  dds_qset_prop(qos, "dds.sec.auth.identity_certificate", file(c.certificate).c_str());
  dds_qset_prop(qos, "dds.sec.auth.private_key", file(c.private_key).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions_ca", file(c.permissions_ca).c_str());
  dds_qset_prop(qos, "dds.sec.access.governance", file(c.governance).c_str());
  dds_qset_prop(qos, "dds.sec.access.permissions", file(c.permissions).c_str());
}

}  // namespace skein::dds
