"""The built-in paper rocket: Table 1 masses, consistency with Isp, a plausible mass model."""

import numpy as np

from rocketjax.constants import STANDARD_GRAVITY
from rocketjax.studies.paper import rocket as paper


def test_table1_masses_and_isp():
    rocket = paper.paper_rocket()
    s1, s2 = rocket.stages
    assert float(s1.mass) == 55.0 and float(s1.structure_mass) == 26.0
    assert float(s2.mass) == 37.0
    np.testing.assert_allclose(float(s2.motor.propellant_mass), 14.7)
    np.testing.assert_allclose(float(s1.mass + s2.mass), 92.0)
    for stage in rocket.stages:  # propellant = T t_b / (Isp g0) within the 2 % model check
        implied = (
            stage.motor.thrust
            * stage.motor.burn_time
            / (stage.motor.propellant_mass * STANDARD_GRAVITY)
        )
        assert abs(float(implied) / 190.0 - 1) < 2e-3


def test_mass_model_components_sum_to_table1():
    components = paper.paper_mass_components()
    dry1 = sum(float(c.mass) for _, c in components["stage 1"])
    dry2 = sum(float(c.mass) for _, c in components["stage 2"])
    np.testing.assert_allclose(dry1, 26.0)
    np.testing.assert_allclose(dry2, 37.0 - 14.7)
    payload = sum(
        float(c.mass) for n, c in components["stage 2"] if n.startswith(("nose", "payload"))
    )
    np.testing.assert_allclose(payload, 12.0)  # the 12 kg payload compartment


def test_mass_report_is_physical():
    report = paper.mass_report(paper.paper_rocket())
    ignition = report["stage 1 ignition"]["centre_of_mass_m"]
    burnout = report["stage 1 burnout"]["centre_of_mass_m"]
    separated = report["after stage 1 separation"]["centre_of_mass_m"]
    burnout2 = report["stage 2 burnout"]["centre_of_mass_m"]
    # The booster grain sits aft of the stack's centre of mass: burning moves it forward; the
    # stage-2 grain is aft of the stage-2 dry centre as well.
    assert 0 < ignition - burnout < 0.6 and 0 < separated - burnout2 < 0.4
    assert 2.0 < ignition < 3.4 and 1.0 < separated < 2.4
    for event in report.values():
        assert event["inertia_yy_kg_m2"] > 10 * event["inertia_xx_kg_m2"] > 0  # slender


def test_dry_reading_of_stage2_is_expressible():
    rocket = paper.paper_rocket(stage2_reading="dry")
    s2 = rocket.stages[1]
    np.testing.assert_allclose(float(s2.structure_mass), 14.7)
    np.testing.assert_allclose(float(s2.motor.propellant_mass), 22.3)
    np.testing.assert_allclose(float(s2.mass), 37.0)
