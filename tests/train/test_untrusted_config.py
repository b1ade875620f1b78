"""A trainer section from someone else names no code to import: rsl-rl class_name."""

import pytest


def test_rsl_rl_class_name_naming_a_module_is_refused_without_consent(tmp_path, monkeypatch):
    from bfc.errors import BfcSpecError
    from bfc.train.config import TrainerSpec
    from bfc.train.rsl_rl import rsl_rl_config

    monkeypatch.delenv("BFC_ALLOW_IMPORTS", raising=False)
    trainer = TrainerSpec(algo="rsl_rl.ppo", hyperparameters={"algorithm": {"class_name": "os:system"}})
    with pytest.raises(BfcSpecError, match="would be imported") as err:
        rsl_rl_config(trainer, "spec.yaml")
    assert err.value.field == "trainer.hyperparameters.algorithm.class_name"
    dotted = TrainerSpec(algo="rsl_rl.ppo", hyperparameters={"actor": {"class_name": "evil.module.Class"}})
    with pytest.raises(BfcSpecError, match="would be imported"):
        rsl_rl_config(dotted)
    assert rsl_rl_config(TrainerSpec(algo="rsl_rl.ppo", hyperparameters={"algorithm": {"class_name": "PPO"}}))
    monkeypatch.setenv("BFC_ALLOW_IMPORTS", "1")
    assert rsl_rl_config(trainer)["algorithm"]["class_name"] == "os:system"
