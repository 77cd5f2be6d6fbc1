from sim.accuracy import METHODS, confusion, run_accuracy


def test_accuracy_quick_counts_add_up(flat_scene, caged_scene):
    report = run_accuracy(flat_scene, caged_scene, quick=True)
    trials = report.data["trials"]
    assert len(trials) == 6
    assert {t["kind"] for t in trials} == {"flat", "ladder"}
    for method in METHODS:
        for kind, counts in report.data["confusion"][method].items():
            chosen = [t for t in trials if kind in ("all", t["kind"])]
            decided = counts["tp"] + counts["fp"] + counts["tn"] + counts["fn"]
            assert decided + counts["refused"] == len(chosen)
            held = sum(t["held"] for t in chosen)
            # true positives and false negatives are exactly the poses that held
            if counts["refused"] == 0:
                assert counts["tp"] + counts["fn"] == held
    assert "accuracy.png" in report.figures


def test_confusion_of_hand_made_trials():
    from sim.accuracy import Trial

    trials = [
        Trial("flat", "a", 1.0, True, "", {m: 0.5 for m in METHODS}),
        Trial("flat", "b", 1.0, False, "", {m: 0.5 for m in METHODS}),
        Trial("ladder", "c", 1.0, False, "", {m: 2.0 for m in METHODS}),
        Trial("ladder", "d", 1.0, True, "", {m: float("inf") for m in METHODS}),
    ]
    table = confusion(trials)["lp"]
    assert table["all"] == {"tp": 1, "fp": 1, "tn": 1, "fn": 1, "refused": 0, "accuracy": 0.5}
    assert table["flat"]["fp"] == 1 and table["ladder"]["fn"] == 1
