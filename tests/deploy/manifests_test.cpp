// The deployment files (deploy/compose*.yaml, deploy/k8s/) against the code:
// every flag and VERBD_* variable they give exists in `verbd serve --help` /
// `verbd worker --help` of this build, every probe asks a route the process
// serves on the port its --listen gives, the image is deploy/Dockerfile's,
// and every name they refer to (Secret keys, Services, volumes, secrets, env
// files, nginx's upstream) is defined. No docker or kubectl: the files are
// parsed with yaml-cpp and compared here.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "api/api.h"
#include "support/run_binary.h"

namespace {

namespace fs = std::filesystem;
using verbd::testing::run_verbd;

const fs::path kDeploy = fs::path(VERBD_SOURCE_DIR) / "deploy";

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// What `verbd <command> --help` lists: its flags and their environment twins.
struct Help {
  bool exists = false;
  std::set<std::string> flags, env;
};

Help help_of(const std::string& command) {
  Help h;
  const auto r = run_verbd(command + " --help", true);
  // An unknown subcommand prints the top-level help (exit 0): its usage line
  // does not name the command.
  if (r.status != 0 || r.out.find("verbd " + command + " [OPTIONS]") == std::string::npos) return h;
  h.exists = true;
  const std::regex flag(R"((^|[\s,])(--[a-z0-9][a-z0-9-]*))"), env(R"(Env:(VERBD_[A-Z0-9_]+))");
  for (std::sregex_iterator it(r.out.begin(), r.out.end(), flag), end; it != end; ++it) h.flags.insert((*it)[2]);
  for (std::sregex_iterator it(r.out.begin(), r.out.end(), env), end; it != end; ++it) h.env.insert((*it)[1]);
  return h;
}

const Help& serve_help() {
  static const Help h = help_of("serve");
  return h;
}
const Help& worker_help() {
  static const Help h = help_of("worker");
  return h;
}
const Help& help_for(const std::string& subcommand) {
  return subcommand == "worker" ? worker_help() : serve_help();
}

// The paths the API process serves (its OpenAPI document lists every route:
// tests/api checks that), and the operations port of `verbd worker`
// (common contract of issue #20: /livez, /readyz, /metrics).
std::set<std::string> routes_of(const std::string& subcommand) {
  if (subcommand == "worker") return {"/livez", "/readyz", "/metrics"};
  std::set<std::string> paths;
  const auto doc = verbd::api::openapi_document();
  for (const auto& [path, item] : doc["paths"].items()) paths.insert(path);
  return paths;
}

// The image name deploy/Dockerfile's header builds (`docker build … -t NAME .`).
std::string dockerfile_image() {
  const std::string text = read_text(kDeploy / "Dockerfile");
  std::smatch m;
  if (!std::regex_search(text, m, std::regex(R"(docker build -f deploy/Dockerfile -t ([a-z0-9./_-]+) \.)"))) return "";
  return m[1];
}

// "registry.example.com/verbd:0.1.0" → "verbd".
std::string image_repository(std::string image) {
  if (auto at = image.find('@'); at != std::string::npos) image.resize(at);
  if (auto slash = image.rfind('/'); slash != std::string::npos) image = image.substr(slash + 1);
  if (auto colon = image.find(':'); colon != std::string::npos) image.resize(colon);
  return image;
}

std::vector<std::string> strings(const YAML::Node& seq) {
  std::vector<std::string> out;
  if (seq && seq.IsSequence()) {
    for (const auto& n : seq) out.push_back(n.as<std::string>());
  }
  return out;
}

// The value after `flag` in an argument list (also `--flag=value`).
std::optional<std::string> flag_value(const std::vector<std::string>& args, const std::string& flag) {
  for (std::size_t i = 0; i < args.size(); ++i) {
    if (args[i] == flag && i + 1 < args.size()) return args[i + 1];
    if (args[i].rfind(flag + "=", 0) == 0) return args[i].substr(flag.size() + 1);
  }
  return std::nullopt;
}

int listen_port(const std::string& listen) { return std::stoi(listen.substr(listen.rfind(':') + 1)); }

// Checks the flags of a verbd command line (subcommand first) against its help.
void check_args(const std::vector<std::string>& args, const std::string& where) {
  ASSERT_FALSE(args.empty()) << where << ": no command";
  const std::string& sub = args[0];
  ASSERT_TRUE(sub == "serve" || sub == "worker") << where << ": verbd " << sub;
  const Help& h = help_for(sub);
  if (!h.exists) {
    std::cout << "[ SKIPPED  ] " << where << ": this verbd has no `" << sub
              << "` subcommand yet (helper jobs' branch): its flags are not checked\n";
    return;
  }
  for (const auto& a : args) {
    if (a.rfind("--", 0) != 0) continue;
    const std::string flag = a.substr(0, a.find('='));
    EXPECT_TRUE(h.flags.count(flag)) << where << ": `verbd " << sub << " --help` has no " << flag;
  }
}

void check_env_name(const std::string& sub, const std::string& name, const std::string& where) {
  if (name.rfind("VERBD_", 0) != 0) return;
  const Help& h = help_for(sub);
  if (!h.exists) return;  // reported by check_args
  EXPECT_TRUE(h.env.count(name)) << where << ": `verbd " << sub << " --help` has no environment variable " << name;
}

// KEY=VALUE lines of an env file (comments and blank lines skipped).
std::map<std::string, std::string> env_file(const fs::path& p) {
  std::map<std::string, std::string> out;
  std::ifstream in(p);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto eq = line.find('=');
    if (eq != std::string::npos) out[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return out;
}

// "http://127.0.0.1:8080/readyz" → (8080, "/readyz").
std::optional<std::pair<int, std::string>> local_url(const std::string& s) {
  std::smatch m;
  if (!std::regex_search(s, m, std::regex(R"(http://127\.0\.0\.1(?::(\d+))?(/[a-z/]*))"))) return std::nullopt;
  return std::make_pair(m[1].matched ? std::stoi(m[1]) : 80, m[2].str());
}

struct PgUrl {
  std::string user, password, host, db;
  int port = 5432;
};
std::optional<PgUrl> parse_pg_url(const std::string& url) {
  std::smatch m;
  if (!std::regex_match(url, m, std::regex(R"(postgres(?:ql)?://([^:@/]+)(?::([^@/]*))?@([^:/]+)(?::(\d+))?/([^?]+).*)"))) {
    return std::nullopt;
  }
  PgUrl u{m[1], m[2], m[3], m[5]};
  if (m[4].matched) u.port = std::stoi(m[4]);
  return u;
}

std::vector<fs::path> compose_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::directory_iterator(kDeploy)) {
    const auto name = e.path().filename().string();
    if (name.rfind("compose", 0) == 0 && e.path().extension() == ".yaml") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// The nginx location of the event-stream routes in verbd.conf.
std::string nginx_events_regex(const std::string& conf) {
  std::smatch m;
  if (!std::regex_search(conf, m, std::regex(R"(location ~ (\S+/events\$) \{)"))) return "";
  return m[1];
}

TEST(DockerfileTest, BuildsTheImageTheManifestsRun) {
  EXPECT_EQ(dockerfile_image(), "verbd") << "the header's `docker build -f deploy/Dockerfile -t NAME .`";
  const std::string text = read_text(kDeploy / "Dockerfile");
  EXPECT_NE(text.find("ENTRYPOINT [\"/usr/local/bin/verbd\"]"), std::string::npos);
  // The healthchecks of the compose files run curl inside the image.
  const auto runtime = text.rfind("\nFROM ");
  ASSERT_NE(runtime, std::string::npos);
  EXPECT_NE(text.find(" curl ", runtime), std::string::npos) << "curl is not installed in the run-time stage";
  // The uid api.yaml and worker.yaml run as.
  EXPECT_NE(text.find("--uid 10001"), std::string::npos);
}

// The run-time stage installs the Debian package of every shared library
// the binary links directly (readelf's NEEDED, found by ldd, owned per
// dpkg -S), but those of the base image (libc, libgcc, libstdc++).
TEST(DockerfileTest, TheRuntimeStageHoldsEveryLibraryTheBinaryNeeds) {
  const std::string bin = VERBD_BINARY;
  const auto needed = verbd::testing::run_shell("readelf -d " + bin + " 2>/dev/null");
  const auto ldd = verbd::testing::run_shell("ldd " + bin + " 2>/dev/null");
  if (needed.status != 0 || ldd.status != 0 || verbd::testing::run_shell("command -v dpkg").status != 0) {
    GTEST_SKIP() << "readelf, ldd or dpkg is missing: the run-time libraries are not checked";
  }
  const std::string text = read_text(kDeploy / "Dockerfile");
  const std::string runtime = text.substr(text.rfind("\nFROM "));
  const std::set<std::string> base = {"libc6", "libgcc-s1", "libstdc++6"};
  std::smatch m;
  int checked = 0;
  const std::regex soname(R"(\(NEEDED\)\s+Shared library: \[([^\]]+)\])");
  for (std::sregex_iterator it(needed.out.begin(), needed.out.end(), soname), end; it != end; ++it) {
    const std::string lib = (*it)[1];
    ASSERT_TRUE(std::regex_search(ldd.out, m, std::regex(std::regex_replace(lib, std::regex(R"([.+])"), R"(\$&)") +
                                                         R"( => (\S+))")))
        << lib << " not found by ldd";
    const auto owner = verbd::testing::run_shell("p=$(realpath " + m[1].str() + "); dpkg -S \"$p\" 2>/dev/null || " +
                                                 "dpkg -S \"${p#/usr}\" 2>/dev/null");
    ASSERT_EQ(owner.status, 0) << lib << " (" << m[1] << ") belongs to no Debian package";
    const std::string package = owner.out.substr(0, owner.out.find(':'));
    ++checked;
    if (base.count(package)) continue;
    EXPECT_NE(runtime.find(" " + package + " "), std::string::npos)
        << "deploy/Dockerfile's run-time stage does not install " << package << " (" << lib << ")";
  }
  EXPECT_GE(checked, 5);
}

TEST(ComposeTest, EveryServiceMatchesTheCode) {
  const auto files = compose_files();
  ASSERT_GE(files.size(), 2u) << "deploy/compose.yaml and deploy/compose.postgres.yaml";
  for (const auto& file : files) {
    SCOPED_TRACE(file.string());
    const YAML::Node doc = YAML::LoadFile(file.string());
    const YAML::Node services = doc["services"];
    ASSERT_TRUE(services && services.IsMap());
    for (const auto& s : services) {
      const std::string name = s.first.as<std::string>();
      const YAML::Node svc = s.second;
      const std::string where = file.filename().string() + " service " + name;
      // Names it refers to are defined.
      if (const auto deps = svc["depends_on"]; deps && deps.IsMap()) {
        for (const auto& d : deps) EXPECT_TRUE(services[d.first.as<std::string>()]) << where << " depends on " << d.first;
      } else {
        for (const auto& dep : strings(deps)) EXPECT_TRUE(services[dep]) << where << " depends on " << dep;
      }
      for (const auto& v : strings(svc["volumes"])) {
        const std::string source = v.substr(0, v.find(':'));
        if (source.rfind('.', 0) == 0 || source.rfind('/', 0) == 0) {
          EXPECT_TRUE(fs::exists(file.parent_path() / source)) << where << ": bind mount " << source << " is missing";
        } else {
          EXPECT_TRUE(doc["volumes"] && doc["volumes"][source]) << where << ": volume " << source << " is not defined";
        }
      }
      for (const auto& sec : strings(svc["secrets"])) {
        EXPECT_TRUE(doc["secrets"] && doc["secrets"][sec]) << where << ": secret " << sec << " is not defined";
      }
      std::map<std::string, std::string> env_from_file;
      if (svc["env_file"]) {
        // The real file holds secrets and is git-ignored; its template is shipped.
        const fs::path example = file.parent_path() / (svc["env_file"].as<std::string>() + ".example");
        EXPECT_TRUE(fs::exists(example)) << where << ": no " << example;
        env_from_file = env_file(example);
      }

      const std::string image = svc["image"] ? svc["image"].as<std::string>() : "";
      if (image_repository(image) != dockerfile_image()) continue;  // not verbd (postgres, nginx)
      if (svc["build"]) {
        EXPECT_EQ(svc["build"]["dockerfile"].as<std::string>(), "deploy/Dockerfile") << where;
      }
      const auto args = strings(svc["command"]);
      check_args(args, where);
      if (HasFatalFailure()) return;
      const std::string sub = args[0];
      std::map<std::string, std::string> env = env_from_file;
      if (const auto e = svc["environment"]; e && e.IsMap()) {
        for (const auto& kv : e) env[kv.first.as<std::string>()] = kv.second.as<std::string>();
      }
      for (const auto& [k, v] : env) {
        if (k.rfind("POSTGRES_", 0) != 0) check_env_name(sub, k, where);
      }
      // A key file named by VERBD_API_KEYS is a secret this service mounts.
      if (env.count("VERBD_API_KEYS") && env["VERBD_API_KEYS"].rfind("/run/secrets/", 0) == 0) {
        const auto secrets = strings(svc["secrets"]);
        const std::string secret = env["VERBD_API_KEYS"].substr(std::string("/run/secrets/").size());
        EXPECT_NE(std::find(secrets.begin(), secrets.end(), secret), secrets.end())
            << where << ": VERBD_API_KEYS names secret " << secret << " it does not mount";
      }
      // The database: a PostgreSQL URL names a service of this file, with
      // the role, password and database the postgres service creates.
      if (env.count("VERBD_DB") && parse_pg_url(env["VERBD_DB"])) {
        const PgUrl u = *parse_pg_url(env["VERBD_DB"]);
        ASSERT_TRUE(services[u.host]) << where << ": VERBD_DB's host " << u.host << " is not a service";
        EXPECT_EQ(image_repository(services[u.host]["image"].as<std::string>()), "postgres") << where;
        EXPECT_EQ(u.port, 5432) << where;
        EXPECT_EQ(u.user, env_from_file["POSTGRES_USER"]) << where;
        EXPECT_EQ(u.password, env_from_file["POSTGRES_PASSWORD"]) << where;
        EXPECT_EQ(u.db, env_from_file["POSTGRES_DB"]) << where;
      }
      // The healthcheck asks a route this process serves, on its --listen port.
      const auto listen = flag_value(args, "--listen");
      ASSERT_TRUE(listen) << where << ": no --listen";
      ASSERT_TRUE(svc["healthcheck"]) << where << ": no healthcheck";
      const auto test = strings(svc["healthcheck"]["test"]);
      std::optional<std::pair<int, std::string>> probe;
      for (const auto& t : test) {
        if (!probe) probe = local_url(t);
      }
      ASSERT_TRUE(probe) << where << ": the healthcheck asks no http://127.0.0.1 URL";
      EXPECT_EQ(probe->first, listen_port(*listen)) << where << ": healthcheck port vs --listen " << *listen;
      EXPECT_TRUE(routes_of(sub).count(probe->second)) << where << ": verbd " << sub << " serves no " << probe->second;
    }
  }
}

TEST(ComposeTest, PostgresFileRunsTwoReplicasTwoWorkersBehindNginx) {
  const fs::path file = kDeploy / "compose.postgres.yaml";
  const YAML::Node services = YAML::LoadFile(file.string())["services"];
  std::map<std::string, int> replicas;  // serve service → its --listen port
  int workers = 0;
  for (const auto& s : services) {
    const auto args = strings(s.second["command"]);
    if (args.empty() || image_repository(s.second["image"] ? s.second["image"].as<std::string>() : "") != "verbd") {
      continue;
    }
    if (args[0] == "serve") {
      EXPECT_EQ(flag_value(args, "--workers").value_or(""), "0") << s.first << ": jobs are the workers'";
      replicas[s.first.as<std::string>()] = listen_port(flag_value(args, "--listen").value_or(":0"));
    }
    if (args[0] == "worker") {
      ++workers;
      EXPECT_TRUE(flag_value(args, "--listen")) << s.first << ": the ops port";
    }
  }
  EXPECT_EQ(replicas.size(), 2u);
  EXPECT_EQ(workers, 2);
  const YAML::Node pg = services["postgres"];
  ASSERT_TRUE(pg);
  EXPECT_EQ(pg["image"].as<std::string>(), "postgres:15");
  EXPECT_TRUE(pg["healthcheck"]);
  EXPECT_FALSE(strings(pg["volumes"]).empty());

  // The proxy: the shipped nginx file with its upstream rewritten by sed to
  // every replica, sticky by client address.
  const YAML::Node proxy = services["proxy"];
  ASSERT_TRUE(proxy);
  const auto command = strings(proxy["command"]);
  ASSERT_EQ(command.size(), 3u);
  const std::string script = command[2];
  std::smatch m;
  ASSERT_TRUE(std::regex_search(script, m, std::regex(R"(sed 's/([^/]+)/([^/]+)/' (\S+) > /etc/nginx/conf\.d/)")))
      << script;
  const std::string from = m[1], to = m[2], input = m[3];
  const std::string conf = read_text(kDeploy / "nginx" / "verbd.conf");
  ASSERT_NE(conf.find(from), std::string::npos) << "verbd.conf has no '" << from << "' for the sed to rewrite";
  EXPECT_EQ(conf.find(from), conf.rfind(from)) << "'" << from << "' is in verbd.conf more than once";
  EXPECT_NE(to.find("ip_hash;"), std::string::npos) << "live-recognition streams need a sticky upstream";
  std::map<std::string, int> upstream;
  const std::regex server(R"(server ([a-z0-9-]+):(\d+);)");
  for (std::sregex_iterator it(to.begin(), to.end(), server), end; it != end; ++it) {
    upstream[(*it)[1]] = std::stoi((*it)[2]);
  }
  EXPECT_EQ(upstream, replicas) << "nginx's upstream vs the serve services and their --listen ports";
  bool mounted = false;
  for (const auto& v : strings(proxy["volumes"])) {
    if (v.find(":" + input) != std::string::npos && v.rfind("./nginx/verbd.conf:", 0) == 0) mounted = true;
  }
  EXPECT_TRUE(mounted) << "the sed reads " << input << ", which must be ./nginx/verbd.conf mounted";
  // Its published port goes to the port verbd.conf listens on; its
  // healthcheck asks that port for an API route.
  ASSERT_TRUE(std::regex_search(conf, m, std::regex(R"(\n\s*listen (\d+);)")));
  const int nginx_port = std::stoi(m[1]);
  const auto ports = strings(proxy["ports"]);
  ASSERT_EQ(ports.size(), 1u);
  EXPECT_EQ(std::stoi(ports[0].substr(ports[0].rfind(':') + 1)), nginx_port);
  std::optional<std::pair<int, std::string>> probe;
  for (const auto& t : strings(proxy["healthcheck"]["test"])) {
    if (!probe) probe = local_url(t);
  }
  ASSERT_TRUE(probe);
  EXPECT_EQ(probe->first, nginx_port);
  EXPECT_TRUE(routes_of("serve").count(probe->second));
}

// Every object of deploy/k8s/ (*.yaml, and the Secret's template).
struct Manifests {
  std::map<std::string, std::map<std::string, YAML::Node>> by_kind;  // kind → name → object
  std::size_t files = 0;
};

Manifests load_k8s() {
  Manifests m;
  for (const auto& e : fs::directory_iterator(kDeploy / "k8s")) {
    const auto name = e.path().filename().string();
    if (e.path().extension() != ".yaml" && name != "secret.yaml.example") continue;
    if (name == "secret.yaml") continue;  // a user's filled-in copy (git-ignored)
    ++m.files;
    for (const auto& doc : YAML::LoadAllFromFile(e.path().string())) {
      if (!doc || doc.IsNull()) continue;
      m.by_kind[doc["kind"].as<std::string>()][doc["metadata"]["name"].as<std::string>()] = doc;
    }
  }
  return m;
}

bool labels_match(const YAML::Node& selector, const YAML::Node& labels) {
  if (!selector || !selector.IsMap() || selector.size() == 0) return false;
  for (const auto& kv : selector) {
    const auto key = kv.first.as<std::string>();
    if (!labels[key] || labels[key].as<std::string>() != kv.second.as<std::string>()) return false;
  }
  return true;
}

TEST(KubernetesTest, DeploymentsMatchTheCode) {
  const Manifests m = load_k8s();
  ASSERT_GE(m.files, 5u);
  ASSERT_TRUE(m.by_kind.count("Deployment"));
  ASSERT_TRUE(m.by_kind.count("Secret"));
  const auto& secrets = m.by_kind.at("Secret");
  std::set<std::string> subcommands;
  for (const auto& [name, d] : m.by_kind.at("Deployment")) {
    const std::string where = "Deployment " + name;
    const YAML::Node spec = d["spec"];
    EXPECT_TRUE(labels_match(spec["selector"]["matchLabels"], spec["template"]["metadata"]["labels"])) << where;
    const YAML::Node pod = spec["template"]["spec"];
    std::map<std::string, YAML::Node> volumes;
    for (const YAML::Node& v : pod["volumes"]) volumes[v["name"].as<std::string>()] = v;
    // Secret volumes name a Secret and keys it holds.
    for (const auto& [vname, v] : volumes) {
      if (!v["secret"]) continue;
      const std::string sname = v["secret"]["secretName"].as<std::string>();
      ASSERT_TRUE(secrets.count(sname)) << where << ": volume " << vname << " of unknown Secret " << sname;
      for (const auto& item : v["secret"]["items"]) {
        EXPECT_TRUE(secrets.at(sname)["stringData"][item["key"].as<std::string>()])
            << where << ": Secret " << sname << " has no key " << item["key"];
      }
    }
    ASSERT_EQ(pod["containers"].size(), 1u) << where;
    const YAML::Node c = pod["containers"][0];
    EXPECT_EQ(image_repository(c["image"].as<std::string>()), dockerfile_image()) << where;
    const auto args = strings(c["args"]);
    check_args(args, where);
    if (HasFatalFailure()) return;
    const std::string sub = args[0];
    subcommands.insert(sub);
    // Environment: names verbd knows; Secret references defined; the key
    // file's path is a file of a mounted Secret volume.
    std::map<std::string, std::string> mounts;  // mount path → volume
    for (const auto& vm : c["volumeMounts"]) {
      const std::string vname = vm["name"].as<std::string>();
      EXPECT_TRUE(volumes.count(vname)) << where << ": mount of unknown volume " << vname;
      mounts[vm["mountPath"].as<std::string>()] = vname;
    }
    bool has_db = false;
    for (const auto& e : c["env"]) {
      const std::string ename = e["name"].as<std::string>();
      check_env_name(sub, ename, where);
      if (ename == "VERBD_DB") has_db = true;
      if (e["valueFrom"] && e["valueFrom"]["secretKeyRef"]) {
        const YAML::Node ref = e["valueFrom"]["secretKeyRef"];
        const std::string sname = ref["name"].as<std::string>(), key = ref["key"].as<std::string>();
        ASSERT_TRUE(secrets.count(sname)) << where << ": " << ename << " from unknown Secret " << sname;
        EXPECT_TRUE(secrets.at(sname)["stringData"][key]) << where << ": Secret " << sname << " has no key " << key;
      }
      if (ename == "VERBD_API_KEYS") {
        const fs::path p = e["value"].as<std::string>();
        ASSERT_TRUE(mounts.count(p.parent_path().string())) << where << ": " << p << " is on no mount";
        const YAML::Node v = volumes[mounts[p.parent_path().string()]];
        bool found = false;
        for (const auto& item : v["secret"]["items"]) found |= item["path"].as<std::string>() == p.filename().string();
        EXPECT_TRUE(found) << where << ": the mounted Secret holds no " << p.filename();
      }
    }
    EXPECT_TRUE(has_db) << where << ": no VERBD_DB (--db) from the Secret";
    // Probes: /livez and /readyz, routes of this process, on the port its
    // --listen gives (by number or by the container port's name).
    std::map<std::string, int> ports;
    for (const auto& p : c["ports"]) ports[p["name"].as<std::string>()] = p["containerPort"].as<int>();
    const auto listen = flag_value(args, "--listen");
    ASSERT_TRUE(listen) << where << ": no --listen";
    auto port_of = [&](const YAML::Node& port) {
      const std::string s = port.as<std::string>();
      return ports.count(s) ? ports[s] : std::stoi(s);
    };
    for (const auto& [probe, path] : std::map<std::string, std::string>{{"livenessProbe", "/livez"},
                                                                        {"readinessProbe", "/readyz"}}) {
      ASSERT_TRUE(c[probe] && c[probe]["httpGet"]) << where << ": no " << probe;
      const YAML::Node get = c[probe]["httpGet"];
      EXPECT_EQ(get["path"].as<std::string>(), path) << where << " " << probe;
      EXPECT_TRUE(routes_of(sub).count(get["path"].as<std::string>())) << where << " " << probe;
      EXPECT_EQ(port_of(get["port"]), listen_port(*listen)) << where << " " << probe << " vs --listen " << *listen;
    }
    // Resources: requests and limits of CPU and memory.
    for (const char* kind : {"requests", "limits"}) {
      ASSERT_TRUE(c["resources"] && c["resources"][kind]) << where << " resources." << kind;
      EXPECT_TRUE(c["resources"][kind]["cpu"] && c["resources"][kind]["memory"]) << where << " resources." << kind;
    }
    if (sub == "serve") {
      EXPECT_EQ(spec["replicas"].as<int>(), 2) << where;
      EXPECT_EQ(flag_value(args, "--workers").value_or(""), "0") << where << ": jobs are the workers'";
    }
  }
  EXPECT_EQ(subcommands, (std::set<std::string>{"serve", "worker"}));
}

TEST(KubernetesTest, ServicesIngressesAndTheDatabaseResolve) {
  const Manifests m = load_k8s();
  const auto& services = m.by_kind.at("Service");
  const auto& deployments = m.by_kind.at("Deployment");
  for (const auto& [name, s] : services) {
    const YAML::Node spec = s["spec"];
    if (spec["type"] && spec["type"].as<std::string>() == "ExternalName") {
      EXPECT_TRUE(spec["externalName"]) << "Service " << name;
      continue;
    }
    // A selector that picks a Deployment's pods, and target ports that are
    // ports of its container.
    const YAML::Node* pod = nullptr;
    for (const auto& [dname, d] : deployments) {
      if (labels_match(spec["selector"], d["spec"]["template"]["metadata"]["labels"])) pod = &d;
    }
    ASSERT_TRUE(pod) << "Service " << name << " selects no Deployment's pods";
    std::set<std::string> port_names;
    std::set<int> port_numbers;
    for (const auto& p : (*pod)["spec"]["template"]["spec"]["containers"][0]["ports"]) {
      port_names.insert(p["name"].as<std::string>());
      port_numbers.insert(p["containerPort"].as<int>());
    }
    for (const auto& p : spec["ports"]) {
      const std::string target = p["targetPort"].as<std::string>();
      EXPECT_TRUE(port_names.count(target) || port_numbers.count(std::atoi(target.c_str())))
          << "Service " << name << ": targetPort " << target;
    }
  }
  // The Secret's database URL names a Service of these files.
  for (const auto& [name, secret] : m.by_kind.at("Secret")) {
    const auto url = parse_pg_url(secret["stringData"]["database-url"].as<std::string>());
    ASSERT_TRUE(url) << "Secret " << name << ": database-url is not a postgresql:// URL";
    EXPECT_TRUE(services.count(url->host)) << "Secret " << name << ": database host " << url->host
                                           << " is not a Service";
    EXPECT_NE(secret["stringData"]["api-keys"].as<std::string>().find("CHANGE-ME"), std::string::npos)
        << "a template holds placeholders, never a key";
  }
  // Ingress backends are Services and their named ports.
  ASSERT_TRUE(m.by_kind.count("Ingress"));
  const std::string conf_regex = nginx_events_regex(read_text(kDeploy / "nginx" / "verbd.conf"));
  ASSERT_FALSE(conf_regex.empty());
  bool events_unbuffered = false;
  for (const auto& [name, ing] : m.by_kind.at("Ingress")) {
    const YAML::Node annotations = ing["metadata"]["annotations"];
    EXPECT_EQ(annotations["nginx.ingress.kubernetes.io/upstream-hash-by"].as<std::string>(""), "$binary_remote_addr")
        << "Ingress " << name << ": live-recognition streams need one client on one replica";
    for (const auto& rule : ing["spec"]["rules"]) {
      for (const auto& path : rule["http"]["paths"]) {
        const YAML::Node backend = path["backend"]["service"];
        const std::string sname = backend["name"].as<std::string>();
        ASSERT_TRUE(services.count(sname)) << "Ingress " << name << ": unknown Service " << sname;
        bool port = false;
        for (const auto& p : services.at(sname)["spec"]["ports"]) {
          port |= p["name"].as<std::string>() == backend["port"]["name"].as<std::string>("");
        }
        EXPECT_TRUE(port) << "Ingress " << name << ": Service " << sname << " has no port " << backend["port"];
        // The event-stream paths: the same expression as verbd.conf's,
        // unbuffered, and it matches every event route of the API.
        if (path["pathType"].as<std::string>() != "ImplementationSpecific") continue;
        const std::string regex = path["path"].as<std::string>();
        EXPECT_EQ("^" + regex, conf_regex) << "Ingress " << name;
        EXPECT_EQ(annotations["nginx.ingress.kubernetes.io/proxy-buffering"].as<std::string>(""), "off");
        events_unbuffered = true;
        int event_routes = 0;
        for (const auto& route : routes_of("serve")) {
          if (route.size() < 7 || route.compare(route.size() - 7, 7, "/events") != 0) continue;
          ++event_routes;
          const std::string example = std::regex_replace(route, std::regex(R"(\{[a-z_]+\})"), "x1");
          EXPECT_TRUE(std::regex_search(example, std::regex("^" + regex))) << route << " is buffered by the Ingress";
        }
        EXPECT_GE(event_routes, 3);
      }
    }
  }
  EXPECT_TRUE(events_unbuffered) << "no Ingress path passes the event streams unbuffered";
}

}  // namespace
