<?xml version="1.0" encoding="utf-8" ?>
<!-- The nonlinear planar towing vehicle (TowingVehicle.fmu, manoeuvre 3: the double lane
     change at the held speed U0) and the towed caster wheel (the rig of Table 2 at
     l = 0.3 m), coupled both ways at the hitch: the vehicle's hitch velocity and
     acceleration in the ground frame (v_hitch_x/y, a_hitch_x/y, a consistent pair) feed
     the trailer's inputs of the same names, the trailer's hitch force (F_hitch_x/y) goes
     back. The one description of the coupled system: read by OSP libcosim and by
     towedwheel.master (fmpy); build_fmu.py with its ssp option packs it into TowedWheelSystem.ssp.
     The vehicle's axles get their low-speed damping below v_low = 1 m/s, i.e. at these
     walking speeds (docs/vehicle_cosim.md, energy across the coupling).
     The FMUs are built into dist/ by build_fmu.py with its vehicle option. -->
<OspSystemStructure xmlns="http://opensimulationplatform.com/MSMI/OSPSystemStructure" version="0.1">
    <StartTime>0.0</StartTime>
    <BaseStepSize>0.001</BaseStepSize>
    <Algorithm>fixedStep</Algorithm>
    <Simulators>
        <Simulator name="car" source="../../dist/TowingVehicle.fmu">
            <InitialValues>
                <InitialValue variable="U0"><Real value="0.6"/></InitialValue>
                <InitialValue variable="manoeuvre"><Real value="3"/></InitialValue>
                <InitialValue variable="lane_offset"><Real value="0.3"/></InitialValue>
                <InitialValue variable="lane_change_length"><Real value="3.0"/></InitialValue>
                <InitialValue variable="lane_hold_length"><Real value="2.0"/></InitialValue>
                <InitialValue variable="lane_start"><Real value="1.0"/></InitialValue>
                <InitialValue variable="h_max"><Real value="0.001"/></InitialValue>
                <InitialValue variable="v_low"><Real value="1.0"/></InitialValue>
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
            <Variable simulator="car" name="v_hitch_x"/>
            <Variable simulator="trailer" name="v_hitch_x"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="car" name="v_hitch_y"/>
            <Variable simulator="trailer" name="v_hitch_y"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="car" name="a_hitch_x"/>
            <Variable simulator="trailer" name="a_hitch_x"/>
        </VariableConnection>
        <VariableConnection>
            <Variable simulator="car" name="a_hitch_y"/>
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
