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
    "x": "=C9+NV9*dt",
    "ez_x": "=-(M10*N10)",
    "pen_fl": "=BJ10+r_free_f-Y10",
    "seg_fl": "=MIN(MATCH(MAX(W10,INDEX(ramp_profile_distance,1)),ramp_profile_distance,1),"
              "ROWS(ramp_profile_distance)-1)",
    "surface_fl": "=IF(BG10>0,INDEX(ramp_profile_height,BH10)+(W10-INDEX(ramp_profile_distance,BH10))*BI10,0)",
    "roll_acc": "=(NH10*O10+NJ10*N10)/I_roll_body",
    "exited": "=MAX(OZ9,IF(OX10>ramp_length,1,0))",
    # extensions: the paper's expression is the IF's "off" branch, exactly
    "spring_fl": "=IF(spring_tables_on>0,CP10,preload_f+k_s_f*H10+(k_e_f-k_s_f)*MIN(H10+d_e_f,"
                 "0)+(k_t_f-k_s_f)*MAX(H10-d_t_f,0))",
    "damper_fl": "=IF(damper_tables_on>0,IF(step_fraction>0,CW10+CR10*((c_t_f-c_n_f)*OA9),IF(H10>d_t_f,"
                 "CW10-c_n_f*OA9+c_t_f*OA9,CW10)),IF(step_fraction>0,c_n_f+(c_t_f-c_n_f)*CR10,IF(H10>d_t_f,c_t_f,"
                 "c_n_f))*OA9)",
    "tyre_fz_fl": "=IF(tyre_limit>0,IF(BK10<=0,0,IF(BK10<p_max_f,k_tyre_f*BK10,"
                  "k_tyre_f*p_max_f+k_rim_f*(BK10-p_max_f))),IF(BK10<=0,0,IF(BK10<p_max_f,k_tyre_f*BK10,"
                  "k_tyre_f*p_max_f+MAX(0,m_wheel_f*(BI10*Z10-AA10)/dt))))*BL10",
    "susp_fl": "=IF(arch_on>0,CQ10+CX10+CY10,CQ10+CX10)",
    # less the parts along the suspension paths, which the wheels carry (ext_fa_c, arm_fa_c)
    "f_x_total": "=IF(OR(aero_on>0,rr_coefficient>0,arm_on>0,slide_on>0,friction_on>0),"
                 "FB10+HF10+(FE10+FR10+(FF10+GB10)+(FG10+GL10)+(FH10+GV10))+(HQ10+HZ10)"
                 "+(II10+IS10+JC10+JM10+JW10+KG10+KQ10+LA10+LK10+LU10+ME10+MO10)"
                 "-((MQ10+MR10)*P10+(MS10+MT10)*P10+MU10*P10+MV10*P10),FB10)",
    "aero_fx": "=IF(aero_on>0,-(HE10*HB10*NV9*ABS(NV9)),0)",
    # the tables' lookups: MATCH/INDEX as the ramp's, in hinge form about the ride segment
    "spring_seg_fl": "=MIN(MATCH(MAX(H10,INDEX(spring_table_f_deflection,1)),spring_table_f_deflection,1),"
                     "ROWS(spring_table_f_deflection)-1)",
    "spring_at_fl": "=CM10+IF(CM10<spring_ride_seg_f,1,0)",
    "spring_curve_fl": "=preload_f+spring_ride_k_f*H10+(CN10-spring_ride_k_f)*(H10-INDEX(spring_table_f_deflection,"
                       "CO10))+(INDEX(spring_table_f_force,CO10)-spring_ride_k_f*INDEX(spring_table_f_deflection,"
                       "CO10)-spring_zero_f)",
    "damper_v_fl": "=IF(damper_extrapolate>0,MIN(MAX(OA9,damper_v_min_f),damper_v_max_f),OA9)",
    "body_contact": "=IF(PS10>0,MAX(PW9,IF(PU10>=0,1,0)),PW9)",
    # thresholds within a step (step_events): a share of 1 and the paper's switch otherwise
    "lip_share_fl": "=IF(AND(step_fraction>0,BG10>0,W10+Z10*dt>ramp_length),MAX(0,(ramp_length-W10)/(Z10*dt)),1)",
    "stop_share_fl": "=IF(step_fraction>0,IF(ABS(OA9*dt)>0,MIN(1,MAX(0,(MAX(H10,H10+OA9*dt)-d_t_f)/ABS(OA9*dt))),"
                     "IF(H10>d_t_f,1,0)),IF(H10>d_t_f,1,0))",
    "contact_share": "=IF(step_fraction>0,IF(AND(OV9>0,OV10<=0),OV9/(OV9-OV10),1),1)",
    "contact_roll_deg": "=IF(step_fraction>0,OE9+QC10*(OE10-OE9),OE10)",     # OP: after exit_pitch_deg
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
        '=IFERROR(INDEX(Simulation!$PY$3:$PY$1503,MATCH(1,Simulation!$OZ$3:$OZ$1503,0)),"not reached")'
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
