// DDS Security credentials (dds/security.hpp, cli/keys.cpp): the grants are least privilege;
// `skein keys` makes credentials that check; every way of breaking them is refused with the
// file and the reason. Time is a parameter of the check, so expiry is tested by asking at
// a later time rather than by waiting.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <algorithm>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "skein/config/loader.hpp"
#include "skein/dds/security.hpp"

namespace fs = std::filesystem;
namespace sd = skein::dds;

namespace {

const std::string kSrc = SKEIN_SOURCE_DIR;

bool has(const std::vector<std::string>& v, const std::string& s) { return std::find(v.begin(), v.end(), s) != v.end(); }

const sd::Grant& grant(const std::vector<sd::Grant>& gs, const std::string& name) {
  return *std::find_if(gs.begin(), gs.end(), [&](const sd::Grant& g) { return g.name == name; });
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// One key folder per test binary run, made by the real `skein keys`.
class Keys : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = ::testing::TempDir() + "skein_keys_" + std::to_string(getpid());
    other_ = dir_ + "_other";
    const std::string bin = std::string(SKEIN_BINARY_DIR) + "/bin/skein keys ";
    ASSERT_EQ(std::system((bin + dir_ + " --scenario " + kSrc + "/scenarios/secure/square_fixed_leader.yaml >/dev/null").c_str()), 0);
    ASSERT_EQ(std::system((bin + other_ + " --scenario " + kSrc + "/scenarios/square_straight.yaml >/dev/null").c_str()), 0);
  }
  static void TearDownTestSuite() {
    fs::remove_all(dir_);
    fs::remove_all(other_);
  }
  /// A copy of the key folder to break.
  std::string copy(const std::string& tag) {
    const std::string d = dir_ + "_" + tag;
    fs::remove_all(d);
    fs::copy(dir_, d, fs::copy_options::recursive);
    fs::permissions(d + "/vehicle-1/key.pem", fs::perms::owner_read | fs::perms::owner_write);
    return d;
  }
  static std::int64_t now() { return static_cast<std::int64_t>(std::time(nullptr)); }
  static std::string dir_, other_;
};
std::string Keys::dir_, Keys::other_;

}  // namespace

TEST(Grants, LeastPrivilegeWithAFixedLeader) {
  const auto sc = skein::config::load_scenario(kSrc + "/scenarios/secure/square_fixed_leader.yaml");
  const auto gs = sd::grants_for(sc);
  ASSERT_EQ(gs.size(), sc.vehicles.size() + 1);
  const sd::Grant& leader = grant(gs, "vehicle-0");
  EXPECT_TRUE(has(leader.publish, "skein_ref_*"));
  EXPECT_TRUE(has(leader.publish, "skein_mission"));
  const sd::Grant& f = grant(gs, "vehicle-2");
  EXPECT_EQ(f.publish, (std::vector<std::string>{"skein_state_2", "skein_presence"}));
  EXPECT_TRUE(has(f.subscribe, "skein_ref_2"));
  EXPECT_FALSE(has(f.subscribe, "skein_ref_*"));
  EXPECT_EQ(grant(gs, "monitor").publish, std::vector<std::string>{"skein_presence"});
}

TEST(Grants, EveryHeirMayLeadWhenLeadershipCanChange) {
  const auto sc = skein::config::load_scenario(kSrc + "/scenarios/square_straight.yaml");
  ASSERT_TRUE(sc.controller.election);
  for (const sd::Grant& g : sd::grants_for(sc)) {
    if (g.name == "monitor") continue;
    EXPECT_TRUE(has(g.publish, "skein_ref_*")) << g.name;
    EXPECT_TRUE(has(g.publish, "skein_mission")) << g.name;
    EXPECT_EQ(std::count_if(g.publish.begin(), g.publish.end(), [](const std::string& t) { return t.rfind("skein_state_", 0) == 0; }), 1)
        << g.name << " publishes one state topic, its own";
  }
}

TEST(Grants, DocumentsNameTheSubjectAndTheTopics) {
  const sd::Grant g{"vehicle-7", {"skein_state_7"}, {"skein_state_*"}};
  const std::string x = sd::permissions_xml(g, "CN=vehicle-7,OU=s,O=skein", 0, 86400);
  EXPECT_NE(x.find("<subject_name>CN=vehicle-7,OU=s,O=skein</subject_name>"), std::string::npos);
  EXPECT_NE(x.find("<not_before>1970-01-01T00:00:00</not_before>"), std::string::npos);
  EXPECT_NE(x.find("<not_after>1970-01-02T00:00:00</not_after>"), std::string::npos);
  EXPECT_NE(x.find("<topic>skein_state_7</topic>"), std::string::npos);
  EXPECT_NE(x.find("<default>DENY</default>"), std::string::npos);
  const std::string gov = sd::governance_xml();
  EXPECT_NE(gov.find("<allow_unauthenticated_participants>false"), std::string::npos);
  EXPECT_NE(gov.find("<data_protection_kind>ENCRYPT"), std::string::npos);
  EXPECT_NE(gov.find("<discovery_protection_kind>ENCRYPT"), std::string::npos);
}

TEST_F(Keys, MadeCredentialsCheckAndKeysArePrivate) {
  for (const char* who : {"vehicle-0", "vehicle-1", "vehicle-2", "vehicle-3", "monitor"}) {
    sd::Credentials c;
    EXPECT_EQ(sd::load_credentials(dir_, who, &c), "") << who;
    struct stat st{};
    ASSERT_EQ(stat(c.private_key.c_str(), &st), 0);
    EXPECT_EQ(st.st_mode & 0777, 0600u) << who;
  }
  struct stat st{};
  ASSERT_EQ(stat((dir_ + "/ca-private").c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0700u);
  EXPECT_FALSE(fs::exists(dir_ + "/vehicle-1/identity_ca.key"));
  EXPECT_EQ(slurp(dir_ + "/vehicle-2/permissions.xml").find("skein_ref_*"), std::string::npos)
      << "a follower of a fixed leader may not publish or read every reference";
}

TEST_F(Keys, ExpiredOrNotYetValidIsRefused) {
  const sd::Credentials c = sd::credentials_in(dir_, "vehicle-1");
  EXPECT_EQ(sd::check_credentials(c, now() + 86400), "");
  const std::string late = sd::check_credentials(c, now() + 400LL * 86400);
  EXPECT_NE(late.find("expired on"), std::string::npos) << late;
  const std::string early = sd::check_credentials(c, now() - 86400);
  EXPECT_NE(early.find("not valid before"), std::string::npos) << early;
}

TEST_F(Keys, MissingFileIsNamed) {
  const std::string d = copy("missing");
  fs::remove(d + "/vehicle-1/cert.pem");
  sd::Credentials c;
  EXPECT_EQ(sd::load_credentials(d, "vehicle-1", &c), fs::absolute(d).lexically_normal().string() + "/vehicle-1/cert.pem: missing");
  EXPECT_NE(sd::load_credentials(d, "vehicle-9", &c).find("vehicle-9/cert.pem: missing"), std::string::npos);
  fs::remove_all(d);
}

TEST_F(Keys, KeyReadableByOthersIsRefused) {
  const std::string d = copy("mode");
  fs::permissions(d + "/vehicle-1/key.pem", fs::perms::group_read | fs::perms::others_read, fs::perm_options::add);
  sd::Credentials c;
  const std::string e = sd::load_credentials(d, "vehicle-1", &c);
  EXPECT_NE(e.find("key.pem: a private key readable by others (mode 0644"), std::string::npos) << e;
  fs::remove_all(d);
}

TEST_F(Keys, AnotherIdentitysKeyIsRefused) {
  const std::string d = copy("swap");
  fs::copy_file(d + "/vehicle-2/key.pem", d + "/vehicle-1/key.pem", fs::copy_options::overwrite_existing);
  sd::Credentials c;
  const std::string e = sd::load_credentials(d, "vehicle-1", &c);
  EXPECT_NE(e.find("vehicle-1/key.pem: not the key of"), std::string::npos) << e;
  fs::remove_all(d);
}

TEST_F(Keys, ACertificateOfAnotherCaIsRefused) {
  const std::string d = copy("ca");
  fs::copy_file(other_ + "/vehicle-1/cert.pem", d + "/vehicle-1/cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(other_ + "/vehicle-1/key.pem", d + "/vehicle-1/key.pem", fs::copy_options::overwrite_existing);
  sd::Credentials c;
  const std::string e = sd::load_credentials(d, "vehicle-1", &c);
  EXPECT_NE(e.find("vehicle-1/cert.pem: not issued by"), std::string::npos) << e;
  fs::remove_all(d);
}

TEST_F(Keys, PermissionsOfAnotherSubjectAreRefused) {
  const std::string d = copy("subject");
  fs::copy_file(d + "/vehicle-2/permissions.p7s", d + "/vehicle-1/permissions.p7s", fs::copy_options::overwrite_existing);
  sd::Credentials c;
  const std::string e = sd::load_credentials(d, "vehicle-1", &c);
  EXPECT_NE(e.find("permissions.p7s: grants subject \"CN=vehicle-2"), std::string::npos) << e;
  fs::remove_all(d);
}

TEST_F(Keys, AlteredOrForeignSignedDocumentsAreRefused) {
  const std::string d = copy("tamper");
  // A follower widening its own grant: the signed text no longer matches its signature.
  std::string p = slurp(d + "/vehicle-2/permissions.p7s");
  const auto at = p.find("<topic>skein_state_2</topic>");
  ASSERT_NE(at, std::string::npos);
  p.replace(at, std::string("<topic>skein_state_2</topic>").size(), "<topic>skein_state_*</topic>");
  std::ofstream(d + "/vehicle-2/permissions.p7s", std::ios::binary | std::ios::trunc) << p;
  sd::Credentials c;
  std::string e = sd::load_credentials(d, "vehicle-2", &c);
  EXPECT_NE(e.find("vehicle-2/permissions.p7s: its signature does not verify"), std::string::npos) << e;
  // A governance signed by another swarm's permissions CA.
  fs::copy_file(other_ + "/governance.p7s", d + "/governance.p7s", fs::copy_options::overwrite_existing);
  e = sd::load_credentials(d, "vehicle-1", &c);
  EXPECT_NE(e.find("governance.p7s: its signature does not verify"), std::string::npos) << e;
  fs::remove_all(d);
}
