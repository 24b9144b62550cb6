// libFuzzer target for what a REST body reaches: an experiment JSON as POST /api/runs
// takes it (prepare_experiment: every field validated, config paths confined, caps,
// controllers designed) and as POST /api/sessions takes it (the same experiment
// prepared as one live run, and the session body's own fields through
// SessionManager::create). The bytes are read as the REST layer reads a body (JSON
// nested at most 64 deep).
//
// Invariants (any break aborts, so libFuzzer records the input): what is refused is
// refused with std::invalid_argument whose message names a field ("experiment.…:" or
// "body.…:") and is writable as JSON, or stopped by the deadline (Cancelled); nothing
// else escapes; a prepared experiment has at least one period to run and stays
// within the run budget's samples. Built and run by scripts/fuzz.
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "hardware/experiment/experiment.h"
#include "server/compute_pool.h"
#include "server/http_reply.h"
#include "server/rest_api.h"
#include "server/session_manager.h"

namespace {

using namespace flexlab;
using nlohmann::json;

[[noreturn]] void broken(const std::string& what) {
  std::fprintf(stderr, "fuzz_experiment_body: invariant broken: %s\n", what.c_str());
  std::abort();
}

// A refusal names its field: "<prefix>…: why".
void check_refusal(const std::invalid_argument& e, const char* prefix) {
  const std::string m = e.what();
  if (m.rfind(prefix, 0) != 0 || m.find(": ") == std::string::npos) {
    broken(std::string("a refusal that names no ") + prefix + " field: " + m);
  }
  (void)json_text(json{{"detail", m}});
}

// What may come out of preparing: an experiment, a refusal naming the field, or the deadline.
template <class F>
void guarded(const char* prefix, F&& f) {
  try {
    f();
  } catch (const Cancelled&) {
  } catch (const std::invalid_argument& e) {
    check_refusal(e, prefix);
  } catch (const std::length_error& e) {  // a session cap (not reached here: one at a time)
    broken(std::string("length_error: ") + e.what());
  } catch (const std::exception& e) {
    broken(std::string("an unnamed failure: ") + e.what());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static SessionManager* sessions = [] {
    SessionManagerOptions o;
    o.config_dir = FLEXLAB_CONFIG_DIR;
    o.max_sessions = 4;
    return new SessionManager(o);  // lives for the whole run
  }();
  struct TooDeep {};
  json body;
  try {
    body = json::parse(std::string(reinterpret_cast<const char*>(data), size), [](int depth, json::parse_event_t, json&) {
      if (depth > kMaxJsonDepth) throw TooDeep{};
      return true;
    });
  } catch (...) {
    return 0;  // 400 "body" in the REST layer
  }
  const CancelToken deadline(CancelToken::clock::now() + std::chrono::seconds(3));
  RunOptions batch;
  batch.check = [&deadline] { deadline.check(); };
  guarded("experiment", [&] {
    const auto pe = prepare_experiment(body, FLEXLAB_CONFIG_DIR, batch);
    if (prepared_samples(*pe) < 1) broken("a prepared experiment with no period to run");
    if (prepared_values(*pe) < static_cast<double>(prepared_samples(*pe))) broken("fewer values than periods");
  });
  // The same body as a session's experiment, and the body as a whole create request.
  for (const json& request : {json{{"experiment", body}}, body}) {
    guarded("body", [&] {
      if (!request.is_object()) return;
      const auto s = sessions->create(request, [&deadline] { deadline.check(); });
      if (s->status()["state"] != "running" && s->status()["state"] != "faulted") broken("a new session neither runs nor faulted");
      sessions->remove(s->id());
    });
  }
  return 0;
}
