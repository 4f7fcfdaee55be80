from semloco.bench.looks import crop_features, run_looks


def test_terrain_looks_predict_the_class_on_unseen_terrain_seeds():
    """Small version of `semloco bench looks` (the full figure uses 200 renders per class)."""
    report = run_looks(renders_per_class=12, train_seeds=3, test_seeds=1, image_size=(212, 120))
    assert report["test_renders"] == 3 * len(report["classes"])
    assert report["accuracy"] >= 0.85, report["per_class_accuracy"]


def test_crop_features_have_a_fixed_length():
    import numpy as np

    a = crop_features(np.zeros((240, 424, 3), np.uint8))
    b = crop_features(np.full((120, 212, 3), 200, np.uint8))
    assert a.shape == b.shape and np.isfinite(a).all()
