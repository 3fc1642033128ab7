"""Seed 004's pipeline on the simulated TWENDY-ONE: gather glove demonstrations, train the forward
model, fit the evaluators, write the pretrained weights into the package (issue 44).

    python scripts/train_pull.py gather OUT --set forward|roll|pull [--per-cell N]
    python scripts/train_pull.py train OUT [--figures docs/] [--weights DIR]

``gather --set forward`` records the forward model's series (the 35 mm sphere, the roll); ``--set
roll|pull`` the evaluator's trials (20-60 mm spheres). Seed 004's amounts are 300 series and
about 250 trials per task; ``--per-cell`` scales them to the machine (docs/results.md says which).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import torch

from handsdk.pull.demonstrations import Trial, gather, load_trials, save_trials, summary, with_drop_steps
from handsdk.pull.evaluation import drop_detection, fitting_series, rollout_errors, series_view, split_trials
from handsdk.pull.features import FEATURE_NAMES
from handsdk.pull.figures import accuracy_figure, prediction_figure
from handsdk.pull.forward_model import ForwardModel, train_forward_model
from handsdk.pull.stability import fit_thresholds
from handsdk.pull.svm import Samples, backward_elimination, fit_svm, trial_samples
from handsdk.pull.tasks import FORWARD_MODEL_SIZE, SIZES, check_task
from handsdk.pull.weights import PullCard

WEIGHTS = Path(__file__).resolve().parents[1] / "handsdk" / "models" / "weights" / "pull"
HELD_OUT_SIZES = (0.04,)  # the size the SVM never trains on (inside the trained range)
SEED_ACCURACY = {"roll": 0.9963, "pull": 0.9919}  # seed 004 Sec. V-A, 10 features

FORWARD_MODES = (("nominal", 0.6), ("close", 0.3), ("open", 0.1))  # Sec. III-A: near misses and opening
EVALUATOR_MODES = (("nominal", 0.6), ("close", 0.4))  # Sec. V: "all failure motions were close"


def _gather(args: argparse.Namespace) -> None:
    started = time.monotonic()
    if args.set == "forward":
        trials = gather("roll", (FORWARD_MODEL_SIZE,), args.per_cell, FORWARD_MODES, seed=args.seed)
    else:
        trials = gather(check_task(args.set), SIZES, args.per_cell, EVALUATOR_MODES, seed=args.seed)
    args.out.mkdir(parents=True, exist_ok=True)
    save_trials(args.out / f"{args.set}.npz", trials)
    print(*summary(trials), sep="\n")
    print(f"{len(trials)} trials in {time.monotonic() - started:.0f} s wall")


def _forward(trials: list[Trial], task: str, args: argparse.Namespace, out: Path) -> ForwardModel:
    """Sec. III-IV: train on most series, test on 10 successful + 10 failed (scaled), figures."""
    n_test = args.test_each
    train, test = split_trials(trials, n_test, n_test, seed=args.seed)
    model = train_forward_model([(t.motors, t.touch) for t in train], epochs=args.epochs, seed=args.seed)
    test_views = [series_view(model, t) for t in test]
    mean, std = rollout_errors(model, test_views)
    train_views = [series_view(model, t) for t in train]
    evaluator, right = fit_thresholds(fitting_series(train_views, predicted=False))
    detection = drop_detection(evaluator, fitting_series(test_views, predicted=True))
    on_measured = drop_detection(evaluator, fitting_series(test_views, predicted=False))
    leads = [lead for lead in detection.leads]
    print(f"{task} forward model: {len(train)} training / {len(test)} test series; rollout error "
          f"{mean:.4f} +- {std:.4f} (scaled, 14 values; seed 0.0255 +- 0.0276)")
    print(f"{task} simple evaluator: thresholds {np.round(evaluator.thresholds, 3).tolist()} "
          f"unstable_above {evaluator.unstable_above.tolist()} rule {'every' if evaluator.every else 'any'}; fitted on measured training series "
          f"({right}/{len(train_views)} judged right); on predicted test series: {detection.within}/"
          f"{len(detection.leads)} drops flagged at the drop or <= 4 steps early, leads {leads}, "
          f"{detection.false_alarms}/{detection.successes} successes falsely flagged; fed the measured test "
          f"series instead: {on_measured.within}/{len(on_measured.leads)} drops in time, "
          f"{on_measured.false_alarms}/{on_measured.successes} false alarms")
    data = {"series_train": len(train), "series_test": len(test), "size_m": sorted({t.info.size for t in trials}),
            "steps_total": int(sum(len(t.motors) for t in trials))}
    model.save(out / f"{task}_forward", PullCard(kind="forward_model", task=task, data=data,
                                                 metrics={"rollout_error_mean": mean, "rollout_error_std": std}))
    evaluator.save(out / f"{task}_thresholds", PullCard(kind="thresholds", task=task, data=data, metrics={
        "drops_within_4_steps": detection.within, "drops": len(detection.leads), "leads": leads,
        "false_alarms": detection.false_alarms, "successes": detection.successes,
        "measured_drops_within_4_steps": on_measured.within, "measured_false_alarms": on_measured.false_alarms}))
    if args.figures is not None:
        ok = next((v for v, t in zip(test_views, test, strict=True) if t.info.success), None)
        bad = next((v for v, t in zip(test_views, test, strict=True) if t.info.drop_step >= 0), None)
        for name, view in (("success", ok), ("failure", bad)):
            if view is not None:
                prediction_figure(view.measured, view.predicted, f"{task} {name} trial",
                                  args.figures / f"pull_forward_{task}_{name}.png")
    return model


def _svm(trials: list[Trial], task: str, args: argparse.Namespace, out: Path) -> None:
    """Sec. V: backward elimination (5-fold CV) on trained sizes, the 10-feature SVM on the others."""
    rng = np.random.default_rng(args.seed)
    held_out = set(HELD_OUT_SIZES)
    samples = trial_samples(trials)
    trained = ~np.isin(np.round(samples.size, 3), list(held_out))

    def pick(mask: np.ndarray, n: int) -> Samples:
        idx = np.flatnonzero(mask)
        ok, bad = idx[samples.stable[idx]], idx[~samples.stable[idx]]
        half = n // 2
        chosen = np.concatenate([rng.choice(ok, min(half, len(ok)), replace=False),
                                 rng.choice(bad, min(n - half, len(bad)), replace=False)])
        return samples.subset(chosen)

    selection = pick(trained, args.selection_samples)
    elimination = backward_elimination(selection, progress=lambda n, a: print(f"  {task}: {n} features, {a:.4f}",
                                                                               flush=True))
    cols, cv = elimination.best_of_size(10)
    fit = pick(trained, args.fit_samples)
    svm = fit_svm(fit, cols)
    test = samples.subset(np.flatnonzero(~trained))
    accuracy = float(np.mean(svm.stable_features(test.features) == test.stable))
    per_size = {}
    for size in SIZES:  # leave one size out, the same 10 features
        rest, this = pick(~np.isclose(samples.size, size), args.fit_samples), np.isclose(samples.size, size)
        per_size[f"{size * 1e3:.0f}mm"] = float(np.mean(fit_svm(rest, cols).stable_features(
            samples.features[this]) == samples.stable[this]))
    print(f"{task} SVM leave-one-size-out accuracy (10 features): " +
          ", ".join(f"{k} {v:.4f}" for k, v in per_size.items()))
    ranking = [FEATURE_NAMES[c] for c in elimination.ranking()[:10]]
    print(f"{task} SVM: {len(samples.stable)} samples ({int(samples.stable.sum())} stable); selection on "
          f"{len(selection.stable)} of sizes {sorted(set(SIZES) - held_out)}; 10 features: CV {cv:.4f}; "
          f"accuracy on the untrained sizes {sorted(held_out)} ({len(test.stable)} samples): {accuracy:.4f} "
          f"(seed {SEED_ACCURACY[task]})")
    print(f"{task} ten most informative: " + "; ".join(ranking))
    svm.save(out / f"{task}_svm", PullCard(kind="svm", task=task, data={
        "samples": len(samples.stable), "selection_samples": len(selection.stable), "fit_samples": len(fit.stable),
        "trained_sizes": sorted(set(SIZES) - held_out), "held_out_sizes": sorted(held_out)},
        metrics={"cv_accuracy_10": cv, "held_out_accuracy": accuracy, "leave_one_size_out": per_size,
                 "ranking": ranking,
                 "curve_n": [len(r) for r in elimination.remaining], "curve_accuracy": elimination.accuracy}))
    if args.figures is not None:
        n = np.array([len(r) for r in elimination.remaining])
        keep = n <= 20
        accuracy_figure(n[keep], np.array(elimination.accuracy)[keep], f"{task} SVM (Fig. {11 if task == 'roll' else 12})",
                        args.figures / f"pull_svm_{task}.png")


def _train(args: argparse.Namespace) -> None:
    torch.set_num_threads(1)  # small networks: threads only contend on a shared machine
    out = args.weights
    for task in args.tasks:
        if args.forward:
            series = with_drop_steps(load_trials(args.data / ("forward.npz" if task == "roll" else "pull.npz")))
            _forward(series, task, args, out)
        if args.svm:
            _svm(with_drop_steps(load_trials(args.data / f"{task}.npz")), task, args, out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = parser.add_subparsers(dest="command", required=True)
    g = sub.add_parser("gather")
    g.add_argument("out", type=Path)
    g.add_argument("--set", choices=("forward", "roll", "pull"), required=True)
    g.add_argument("--per-cell", type=int, default=10, help="trials per size and start offset")
    g.add_argument("--seed", type=int, default=0)
    t = sub.add_parser("train")
    t.add_argument("data", type=Path, help="the folder gather wrote")
    t.add_argument("--weights", type=Path, default=WEIGHTS, help="where the models go (default: the package's)")
    t.add_argument("--figures", type=Path, default=None, help="write the PNG figures here (docs/)")
    t.add_argument("--tasks", nargs="+", default=["roll", "pull"])
    t.add_argument("--no-forward", dest="forward", action="store_false")
    t.add_argument("--no-svm", dest="svm", action="store_false")
    t.add_argument("--epochs", type=int, default=40)
    t.add_argument("--test-each", type=int, default=10, help="successful and failed test series (seed: 10 each)")
    t.add_argument("--selection-samples", type=int, default=600)
    t.add_argument("--fit-samples", type=int, default=3000)
    t.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    if args.command == "gather":
        _gather(args)
    else:
        _train(args)


if __name__ == "__main__":
    main()
