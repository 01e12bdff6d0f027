"""Golden formula text: what an analyst reads in the Simulation sheet for a few columns."""
from __future__ import annotations

import pytest

from sheetsim.engine import n_rows
from sheetsim.model import model_of
from sheetsim.expr import to_excel
from sheetsim.workbook import layout as L
from sheetsim.workbook.writer import _templates, summary_formula


@pytest.fixture(scope="module")
def printed(convertible):
    model = model_of(convertible)
    lay = L.Layout.plan(model, convertible, n_rows(convertible))
    names = L.FormulaNames(lay)
    first, later = _templates(model, names)
    cols = model.column_names()

    def formula(name, row=10, first_row=False):
        text = (first if first_row else later)[cols.index(name)]
        return text.format(r=row, p=row - 1)

    return model, lay, names, formula


GOLDEN = {
    "t": "=B10*dt",
    "step": "=B9+1",
    "x": "=C9+OR9*dt",
    "ez_x": "=IF(yaw_on>0,Q10*(-(S10*T10))-P10*(-R10),-(S10*T10))",
    "pen_fl": "=BY10+r_free_f-AN10",
    "seg_fl": "=MIN(MATCH(MAX(AL10,INDEX(ramp_profile_distance,1)),ramp_profile_distance,1),ROWS(ramp_profile_d"
              "istance)-1)",
    "surface_fl": "=IF(BV10>0,INDEX(ramp_profile_height,BW10)+(AL10-INDEX(ramp_profile_distance,BW10))*BX10,0)",
    "roll_acc": "=IF(yaw_on>0,OC10-U10*N10*O10-T10*OF10,(NT10*U10+NV10*T10)/I_roll_body)",
    "exited": "=MAX(PY9,IF(PW10>ramp_length,1,0))",
    # extensions: the paper's expression is the IF's "off" branch, exactly
    "spring_fl": "=IF(spring_tables_on>0,DE10,preload_f+k_s_f*H10+(k_e_f-k_s_f)*MIN(H10+d_e_f,0)+(k_t_f-k_s_f)*MAX"
                 "(H10-d_t_f,0))",
    "damper_fl": "=IF(damper_tables_on>0,IF(step_fraction>0,DL10+DG10*((c_t_f-c_n_f)*OX9),IF(H10>d_t_f,DL10-c_n_f*"
                 "OX9+c_t_f*OX9,DL10)),IF(step_fraction>0,c_n_f+(c_t_f-c_n_f)*DG10,IF(H10>d_t_f,c_t_f,c_n_f))*OX9)",
    # the stiff law's rim: a spring and a damper on the approach speed, never pulling
    "tyre_fz_fl": "=IF(tyre_limit>0,IF(BZ10<=0,0,IF(BZ10<p_max_f,k_tyre_f*BZ10,k_tyre_f*p_max_f+MAX(0,k_rim_f*(BZ10"
                  "-p_max_f)+2*rim_damping_ratio*SQRT(k_rim_f*m_wheel_f)*(BX10*AO10-AP10)))),IF(BZ10<=0,0,IF(BZ10<p_"
                  "max_f,k_tyre_f*BZ10,k_tyre_f*p_max_f+MAX(0,m_wheel_f*(BX10*AO10-AP10)/dt))))*CA10",
    "susp_fl": "=IF(arch_on>0,DF10+DM10+DN10,DF10+DM10)",
    # less the parts along the suspension paths, which the wheels carry (ext_fa_c, arm_fa_c)
    # with an extension force on, the corners add left and right first (mirror-exact, model.md §10.2);
    # the arms' and the body points' shares only with their switch on (a loop without them skips them)
    "f_x_total": "=IF(OR(aero_on>0,rr_coefficient>0,arm_on>0,slide_on>0,friction_on>0),FD10+FG10+(FJ10+FM10)+HR10+"
                 "(FT10+GD10+(FU10+GN10)+(FV10+GX10+(FW10+HH10)))+IF(arm_on>0,IC10+IL10,0)+IF(slide_on>0,IU10+JE10+"
                 "JO10+JY10+KI10+KS10+LC10+LM10+LW10+MG10+MQ10+NA10,0)-((NC10+ND10)*V10+(NE10+NF10)*V10+(NG10*V10+"
                 "NH10*V10)),FQ10)",
    "aero_fx": "=IF(aero_on>0,-(HQ10*HN10*OR9*ABS(OR9)),0)",
    # the tables' lookups: MATCH/INDEX as the ramp's, in hinge form about the ride segment
    "spring_seg_fl": "=MIN(MATCH(MAX(H10,INDEX(spring_table_f_deflection,1)),spring_table_f_deflection,1),ROWS(spring_"
                     "table_f_deflection)-1)",
    "spring_at_fl": "=DB10+IF(DB10<spring_ride_seg_f,1,0)",
    "spring_curve_fl": "=preload_f+spring_ride_k_f*H10+(DC10-spring_ride_k_f)*(H10-INDEX(spring_table_f_deflection,DD10)"
                       ")+(INDEX(spring_table_f_force,DD10)-spring_ride_k_f*INDEX(spring_table_f_deflection,DD10)-spring"
                       "_zero_f)",
    "damper_v_fl": "=IF(damper_extrapolate>0,MIN(MAX(OX9,damper_v_min_f),damper_v_max_f),OX9)",
    "body_contact": "=IF(QR10>0,MAX(QV9,IF(QT10>=0,1,0)),QV9)",
    # thresholds within a step (step_events): a share of 1 and the paper's switch otherwise
    # the part of the step before the lip or the strip's side edge, whichever comes first
    "lip_share_fl": "=MIN(IF(AND(step_fraction>0,BV10>0,AL10+AO10*dt>ramp_length),MAX(0,(ramp_length-AL10)/(AO10*dt)),"
                    "1),IF(AND(step_fraction>0,BV10>0,ABS(AM10+AQ10*dt-ramp_y)>ramp_half_width),MAX(0,(IF(AM10+AQ10*"
                    "dt>ramp_y,ramp_y+ramp_half_width,ramp_y-ramp_half_width)-AM10)/(AQ10*dt)),1))",
    "stop_share_fl": "=IF(step_fraction>0,IF(ABS(OX9*dt)>0,MIN(1,MAX(0,(MAX(H10,H10+OX9*dt)-d_t_f)/ABS(OX9*dt))),IF(H1"
                     "0>d_t_f,1,0)),IF(H10>d_t_f,1,0))",
    "contact_share": "=IF(step_fraction>0,IF(AND(PU9>0,PU10<=0),PU9/(PU9-PU10),1),1)",
    "contact_roll_deg": "=IF(step_fraction>0,PB9+RC10*(PB10-PB9),PB10)",     # RC: after exit_yaw_deg
}


@pytest.mark.parametrize("column", sorted(GOLDEN))
def test_golden_formula(printed, column):
    *_, formula = printed
    assert formula(column) == GOLDEN[column]


def test_first_row_holds_the_initial_state(printed):
    *_, formula = printed
    assert formula("step", row=3, first_row=True) == "=0"
    assert formula("x", row=3, first_row=True) == "=x_start"
    assert formula("vx", row=3, first_row=True) == "=speed_ms"
    assert formula("t", row=3, first_row=True) == "=B3*dt"      # time from the step, never summed


def test_summary_and_derived_formulas(printed):
    model, lay, names, _ = printed
    items = {i.key: i for i in model.summary}
    assert summary_formula(items["ramp_exit_time_s"], lay, model) == \
        '=IFERROR(INDEX(Simulation!$QX$3:$QX$1503,MATCH(1,Simulation!$PY$3:$PY$1503,0)),"not reached")'
    # a last item: at the last row where the model applies (docs/model.md §5.9)
    valid = lay.sim_range("model_valid")
    assert summary_formula(items["max_wheel_speed_m_s"], lay, model) == \
        f"=INDEX({lay.sim_range('max_wheel_speed')},COUNTIF({valid},1))"
    assert valid.startswith("Simulation!$") and valid.endswith("$3:$" + valid.split("$")[-2] + "$1503")
    derived = {d.name: to_excel(d.expr, names) for d in model.derived}
    assert derived["preload_f"] == "m_body*g*b_cg/wheelbase/2"
    assert derived["I_roll_body"] == "I_roll-2*m_wheel_f*(track_f/2)^2-2*m_wheel_r*(track_r/2)^2"
    assert derived["spring_ride_seg_f"] == ("MIN(MATCH(MAX(0,INDEX(spring_table_f_deflection,1)),spring_table_f_deflection,1),"
                                            "ROWS(spring_table_f_deflection)-1)")
    assert derived["spring_zero_f"] == ("INDEX(spring_table_f_force,spring_ride_seg_f)"
                                        "-spring_ride_k_f*INDEX(spring_table_f_deflection,spring_ride_seg_f)")
    assert derived["damper_v_max_f"] == "INDEX(damper_table_f_velocity,ROWS(damper_table_f_velocity))"
