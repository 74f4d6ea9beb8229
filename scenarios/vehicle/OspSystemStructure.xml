<?xml version="1.0" encoding="utf-8" ?>
<!-- The towing car and the towed caster wheel (the rig of Table 2 at l = 0.3 m), coupled
     both ways at the hitch. Read by OSP libcosim and by towedwheel.master (fmpy).
     The FMUs are built into dist/ by build_fmu.py with its car option.
     The car's v, w, wdot feed the trailer's v_hitch_x, v_hitch_y, a_hitch_y; the trailer's
     a_hitch_x stays 0, consistent with this car's constant forward speed. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
    <StartTime>0.0</StartTime>
    <BaseStepSize>0.001</BaseStepSize>
    <Algorithm>fixedStep</Algorithm>
    <Simulators>
        <Simulator name="car" source="../../dist/TowingCar.fmu">
            <InitialValues>
                <InitialValue variable="U"><Real value="0.6"/></InitialValue>
                <InitialValue variable="manoeuvre"><Real value="1"/></InitialValue>
                <InitialValue variable="lane_offset"><Real value="0.3"/></InitialValue>
                <InitialValue variable="lane_change_length"><Real value="3.0"/></InitialValue>
                <InitialValue variable="lane_hold_length"><Real value="2.0"/></InitialValue>
                <InitialValue variable="lane_start"><Real value="1.0"/></InitialValue>
            </InitialValues>
        </Simulator>
        <Simulator name="trailer" source="../../dist/TowedWheel.fmu">
            <InitialValues>
                <InitialValue variable="v_hitch_x"><Real value="0.6"/></InitialValue>
                <InitialValue variable="l"><Real value="0.3"/></InitialValue>
                <InitialValue variable="sigma"><Real value="0.13"/></InitialValue>
                <InitialValue variable="a"><Real value="0.0395"/></InitialValue>
                <InitialValue variable="J_A"><Real value="3.6132"/></InitialValue>
                <InitialValue variable="k"><Real value="62600.0"/></InitialValue>
                <InitialValue variable="b"><Real value="19.0"/></InitialValue>
                <InitialValue variable="b_t"><Real value="0.61"/></InitialValue>
                <InitialValue variable="F_z"><Real value="180.0"/></InitialValue>
                <InitialValue variable="mu_s"><Real value="1.5"/></InitialValue>
                <InitialValue variable="mu_d"><Real value="1.0"/></InitialValue>
                <InitialValue variable="m"><Real value="10.0"/></InitialValue>
                <InitialValue variable="l_c"><Real value="0.15"/></InitialValue>
                <InitialValue variable="psidot0"><Real value="-0.001"/></InitialValue>
            </InitialValues>
        </Simulator>
    </Simulators>
    <Connections>
        <VariableConnection>
            <Variable simulator="car" name="v"/>
            <Variable simulator="trailer" name="v_hitch_x"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="car" name="w"/>
            <Variable simulator="trailer" name="v_hitch_y"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="car" name="wdot"/>
            <Variable simulator="trailer" name="a_hitch_y"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="trailer" name="F_hitch_x"/>
            <Variable simulator="car" name="F_hitch_x"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="trailer" name="F_hitch_y"/>
            <Variable simulator="car" name="F_hitch_y"/>
        </VariableConnection>
    </Connections>
</OspSystemStructure>
