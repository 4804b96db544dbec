// omni-fake-devices: a fake Realman arm controller, a fake Inspire hand and (with
// --camera-port) a fake network camera for running omni-robot by hand without the robot:
//
//   omni-fake-devices [--realman-port 18080] [--inspire-link /tmp/omni-fake-inspire] [--camera-port N]
//   omni-robot run --config apps/robot/configs/realman_inspire_fake.yaml --duration 10
//
// The Realman fake listens on 127.0.0.1:<port>; the Inspire fake is a pseudo-terminal whose
// slave is symlinked at <inspire-link> (so the config can name a fixed path). The arm starts
// at sim.yaml's home pose, the hand open. The camera serves a 160x120 MJPEG stream at 30 Hz
// on http://127.0.0.1:<N>/stream.mjpg (a view's source: stream, camera/stream_camera.cpp).
// Type a fault on stdin to try the app's hold and reconnect: drop, stall, garbage, split-arm,
// resume (arm); silent, corrupt, split, noise, normal (hand); camera-stall, camera-drop,
// camera-resume (camera).
// Every second a status line; Ctrl-C ends.
#include <poll.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>

#include "fakes/fake_inspire_hand.h"
#include "fakes/fake_mjpeg_camera.h"
#include "fakes/fake_realman_controller.h"

namespace {

volatile std::sig_atomic_t stop = 0;
void on_signal(int) { stop = 1; }

int usage(const char* program) {
  std::fprintf(stderr, "usage: %s [--realman-port N] [--inspire-link PATH] [--camera-port N] [--duration S]\n", program);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  int port = 18080, camera_port = -1;
  std::string link_path = "/tmp/omni-fake-inspire";
  double duration_s = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") return usage(argv[0]) - 2;
    if (i + 1 >= argc) return usage(argv[0]);
    const char* value = argv[++i];
    if (arg == "--realman-port") {
      port = std::atoi(value);
    } else if (arg == "--inspire-link") {
      link_path = value;
    } else if (arg == "--camera-port") {
      camera_port = std::atoi(value);
    } else if (arg == "--duration") {
      duration_s = std::atof(value);
    } else {
      return usage(argv[0]);
    }
  }
  if (port < 0 || port > 65535 || camera_port < -1 || camera_port > 65535) return usage(argv[0]);
  try {
    // sim.yaml's home pose [0, 0.5991, 0, 2.0957, 0, 0, 0] rad in 0.001 deg.
    omni::robot::fakes::FakeRealmanController arm({.dof = 7, .port = port, .joints = {0, 34326, 0, 120074, 0, 0, 0}});
    omni::robot::fakes::FakeInspireHand hand;
    std::error_code error;
    if (std::filesystem::is_symlink(link_path, error)) std::filesystem::remove(link_path, error);
    std::filesystem::create_symlink(hand.slave_path(), link_path);
    std::unique_ptr<omni::robot::fakes::FakeMjpegCamera> camera;
    if (camera_port >= 0) camera = std::make_unique<omni::robot::fakes::FakeMjpegCamera>(
        omni::robot::fakes::FakeMjpegCamera::Options{.port = camera_port});

    std::printf("fake Realman controller: 127.0.0.1:%d\n", arm.port());
    std::printf("fake Inspire hand:       %s (-> %s)\n", link_path.c_str(), hand.slave_path().c_str());
    if (camera) std::printf("fake network camera:     %s\n", camera->url().c_str());
    std::printf("run:  omni-robot run --config apps/robot/configs/realman_inspire_fake.yaml --duration 10\n");
    std::printf("faults on stdin: drop | stall | garbage | split-arm | resume (arm); "
                "silent | corrupt | split | noise | normal (hand)%s\n",
                camera ? "; camera-stall | camera-drop | camera-resume (camera)" : "");
    std::fflush(stdout);

    std::signal(SIGINT, on_signal);
    std::signal(SIGTERM, on_signal);
    int seconds = 0;
    bool reading_input = true;
    while (!stop && (duration_s <= 0 || seconds < duration_s)) {
      pollfd input{reading_input ? STDIN_FILENO : -1, POLLIN, 0};  // fd -1: just the 1 s tick
      if (::poll(&input, 1, 1000) > 0 && (input.revents & (POLLIN | POLLHUP))) {
        std::string fault;
        if (!std::getline(std::cin, fault)) {
          reading_input = false;  // stdin closed (run from a script): serve on
          continue;
        }
        if (fault == "drop") arm.drop_link();
        else if (fault == "stall") arm.stall(true);
        else if (fault == "garbage") arm.garbage(true);
        else if (fault == "split-arm") arm.split_replies(true);
        else if (fault == "resume") { arm.stall(false); arm.garbage(false); arm.split_replies(false); }
        else if (fault == "silent") hand.silent(true);
        else if (fault == "corrupt") hand.corrupt_replies(1);
        else if (fault == "split") hand.split_replies(true);
        else if (fault == "noise") hand.noise(true);
        else if (fault == "normal") { hand.silent(false); hand.split_replies(false); hand.noise(false); }
        else if (camera && fault == "camera-stall") camera->stall(true);
        else if (camera && fault == "camera-drop") camera->drop_clients();
        else if (camera && fault == "camera-resume") camera->stall(false);
        else if (!fault.empty()) std::printf("unknown fault '%s'\n", fault.c_str());
        continue;
      }
      ++seconds;
      std::printf("arm: %llu connections, %llu frames accepted, %llu rejected (10 deg rule), %llu state requests | "
                  "hand: %llu requests, %llu angle writes, %llu bad frames\n",
                  static_cast<unsigned long long>(arm.connections()), static_cast<unsigned long long>(arm.frames_accepted()),
                  static_cast<unsigned long long>(arm.violations()), static_cast<unsigned long long>(arm.state_requests()),
                  static_cast<unsigned long long>(hand.requests()), static_cast<unsigned long long>(hand.angle_writes()),
                  static_cast<unsigned long long>(hand.bad_requests()));
      if (camera) {
        std::printf("camera: %llu connections, %llu frames sent\n", static_cast<unsigned long long>(camera->connections()),
                    static_cast<unsigned long long>(camera->frames_sent()));
      }
      std::fflush(stdout);
    }
    std::filesystem::remove(link_path, error);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "omni-fake-devices: %s\n", e.what());
    return 1;
  }
  return 0;
}
