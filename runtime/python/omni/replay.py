"""Replays recorded episodes through omni.OmniPolicy, as a Python eval loop would drive it,
and reports the per-joint action error against the recorded actions.

    PYTHONPATH=build/python /usr/bin/python3 -m omni.replay MODEL.omni EPISODE.hdf5... [--output-dir DIR]

Episodes are ACT's HDF5 layout (what `omni-robot record` writes): /observations/images/<view>
uint8 [T, H, W, 3] RGB, /observations/qpos [T, D], /action [T, A]. Each step feeds its frames
and qpos to select_action() (the views by the model's camera_names) and compares with the
recorded action; the policy is reset at every episode. --output-dir writes
replay_actions_<i>.npy per episode in omni-robot replay's layout (float64 [T, 1 + 2A]: the step
time t / camera_hz, the chunk's first action, the ensembled one), so the two can be compared
byte for byte when omni-robot replays the same frames (masking.mode: none for frames recorded
masked, since the policy here sees the frames as stored).
"""

import argparse
import os
import sys

import numpy as np

from ._omni import Error
from .policy import OmniPolicy


def write_npy_durably(path, array):
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        np.save(f, array)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def replay_episode(policy, path, max_steps=0):
    """(first, ensembled, recorded) float64 arrays [T, A] for one episode."""
    import h5py  # Debian's python3-h5py; only this tool needs it

    with h5py.File(path, "r") as f:
        images = {name: f["observations/images"][name] for name in policy.camera_names
                  if name in f["observations/images"]}
        missing = [name for name in policy.camera_names if name not in images]
        if missing:
            raise ValueError(f"{path}: no /observations/images/{missing[0]} (the model's views: "
                             f"{', '.join(policy.camera_names)})")
        qpos, action = f["observations/qpos"], f["action"]
        steps = len(action) if max_steps <= 0 else min(len(action), max_steps)
        policy.reset()
        first, ensembled = np.zeros((steps, policy.action_dim)), np.zeros((steps, policy.action_dim))
        for t in range(steps):
            observation = {f"observation.images.{name}": images[name][t] for name in policy.camera_names}
            observation["observation.state"] = qpos[t]
            ensembled[t] = policy.select_action(observation)
            first[t] = policy.last_chunk[0]
        return first, ensembled, np.asarray(action[:steps], dtype=np.float64)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python3 -m omni.replay", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model", help="the policy (.omni)")
    ap.add_argument("episodes", nargs="+", help="ACT HDF5 episode files")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--task", help="the DABN task (default: the model's first)")
    ap.add_argument("--dabn", choices=["freeze", "adapt"], default="freeze")
    ap.add_argument("--ensemble-k", type=float, default=0.01, help="ACT's temporal ensembling weight (default 0.01)")
    ap.add_argument("--camera-hz", type=float, default=30, help="the recording rate, for the step times (default 30)")
    ap.add_argument("--max-steps", type=int, default=0, help="per episode, 0 = all")
    ap.add_argument("--output-dir", help="write replay_actions_<i>.npy here")
    args = ap.parse_args(argv)

    try:
        policy = OmniPolicy(args.model, threads=args.threads, task=args.task, dabn=args.dabn, ensemble_k=args.ensemble_k)
    except (Error, ValueError) as e:
        print(f"omni.replay: {e}", file=sys.stderr)
        return 1
    if args.output_dir:
        os.makedirs(args.output_dir, exist_ok=True)
    errors_first, errors_ensembled = [], []
    for i, path in enumerate(args.episodes):
        try:
            first, ensembled, recorded = replay_episode(policy, path, args.max_steps)
        except (OSError, KeyError, ValueError) as e:
            print(f"omni.replay: {path}: {e}", file=sys.stderr)
            return 1
        errors_first.append(np.abs(first - recorded))
        errors_ensembled.append(np.abs(ensembled - recorded))
        print(f"replay: {path}: {len(recorded)} steps, MAE first {errors_first[-1].mean():.6f} "
              f"ensembled {errors_ensembled[-1].mean():.6f}")
        if args.output_dir:
            # As omni-robot's clock: whole nanoseconds per camera period (core/clock.h).
            period_ns = int(1e9 / args.camera_hz + 0.5)
            times = (np.arange(len(recorded), dtype=np.int64) * period_ns).astype(np.float64) * 1e-9
            write_npy_durably(os.path.join(args.output_dir, f"replay_actions_{i}.npy"),
                              np.column_stack([times, first, ensembled]))
    first, ensembled = np.concatenate(errors_first), np.concatenate(errors_ensembled)
    print(f"{'joint':<6} {'MAE first':>12} {'max first':>12} {'MAE ens':>12} {'max ens':>12}")
    for j in range(first.shape[1]):
        print(f"{j:<6} {first[:, j].mean():12.6f} {first[:, j].max():12.6f} {ensembled[:, j].mean():12.6f} "
              f"{ensembled[:, j].max():12.6f}")
    print(f"{'all':<6} {first.mean():12.6f} {first.max():12.6f} {ensembled.mean():12.6f} {ensembled.max():12.6f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
