<?xml version="1.0" encoding="UTF-8" ?>
<!-- SPHERIC 2 for DualSPHysics 5.4, written by ngrid validation/spheric2/dsph/make_case.py (dp 0.01, wall dbc, end 6): edit that script, not this file -->
<case>
    <casedef>
        <constantsdef>
            <gravity x="0" y="0" z="-9.81" />
            <rhop0 value="1000" />
            <rhopgradient value="2" />
            <hswl value="0.55" auto="false" />
            <gamma value="7" />
            <speedsystem value="0" auto="true" />
            <coefsound value="20" />
            <speedsound value="0" auto="true" />
            <coefh value="1.0" />
            <cflnumber value="0.2" />
        </constantsdef>
        <mkconfig boundcount="240" fluidcount="9" />
        <geometry>
            <definition dp="0.01">
                <pointref x="0" y="0" z="0" />
                <pointmin x="-0.05" y="-0.05" z="-0.05" />
                <pointmax x="3.27" y="1.05" z="1.05" />
            </definition>
            <commands>
                <mainlist>
                    <setshapemode>dp | bound</setshapemode>
                    <setdrawmode mode="full" />
                    <setmkbound mk="0" />
                    <drawbox>
                        <boxfill>bottom | left | right | front | back</boxfill>
                        <point x="0" y="0" z="0" />
                        <size x="3.22" y="1" z="1" />
                        <layers vdp="0,1,2,3" />
                    </drawbox>
                    <setmkbound mk="1" />
                    <drawbox>
                        <boxfill>top | left | right | front | back</boxfill>
                        <point x="0.66" y="0.3" z="0" />
                        <size x="0.16" y="0.4" z="0.16" />
                        <layers vdp="0,-1,-2,-3" />
                    </drawbox>
                    <setmkfluid mk="0" />
                    <fillbox x="2.606" y="0.5" z="0.275">
                        <modefill>void</modefill>
                        <point x="1.992" y="0" z="0" />
                        <size x="1.228" y="1" z="0.55" />
                    </fillbox>
                    <shapeout file="" />
                </mainlist>
            </commands>
        </geometry>
    </casedef>
    <execution>
        <special>
            <gauges>
                <default>
                    <savevtkpart value="false" />
                    <computedt value="0.001" />
                    <output value="true" />
                    <outputdt value="0" />
                </default>
                <swl name="H1">
                    <masslimit coef="0.5" />
                    <pointdp coefdp="0.5" />
                    <point0 x="0.496" y="0.5" z="0" />
                    <point2 x="0.496" y="0.5" z="1" />
                </swl>
                <swl name="H2">
                    <masslimit coef="0.5" />
                    <pointdp coefdp="0.5" />
                    <point0 x="0.992" y="0.5" z="0" />
                    <point2 x="0.992" y="0.5" z="1" />
                </swl>
                <swl name="H3">
                    <masslimit coef="0.5" />
                    <pointdp coefdp="0.5" />
                    <point0 x="1.488" y="0.5" z="0" />
                    <point2 x="1.488" y="0.5" z="1" />
                </swl>
                <swl name="H4">
                    <masslimit coef="0.5" />
                    <pointdp coefdp="0.5" />
                    <point0 x="2.638" y="0.5" z="0" />
                    <point2 x="2.638" y="0.5" z="1" />
                </swl>
                <mesh name="Front">
                    <point x="0.845980762" y="0.4745" z="0.021" />
                    <vec1 x="0" y="0" z="1" />
                    <vec2 x="0" y="0" z="0" />
                    <vec3 x="0" y="0" z="0" />
                    <size1 length="0.12" distpt="0.04" />
                    <outputdata value="rhop" />
                    <outputfmt value="csv" />
                    <kclimit value="0.5" />
                    <kcdummy value="0" />
                </mesh>
                <mesh name="Top">
                    <point x="0.799" y="0.4745" z="0.185980762" />
                    <vec1 x="-1" y="0" z="0" />
                    <vec2 x="0" y="0" z="0" />
                    <vec3 x="0" y="0" z="0" />
                    <size1 length="0.12" distpt="0.04" />
                    <outputdata value="rhop" />
                    <outputfmt value="csv" />
                    <kclimit value="0.5" />
                    <kcdummy value="0" />
                </mesh>
                <mesh name="Front_near">
                    <point x="0.825" y="0.4745" z="0.021" />
                    <vec1 x="0" y="0" z="1" />
                    <vec2 x="0" y="0" z="0" />
                    <vec3 x="0" y="0" z="0" />
                    <size1 length="0.12" distpt="0.04" />
                    <outputdata value="rhop" />
                    <outputfmt value="csv" />
                    <kclimit value="0.5" />
                    <kcdummy value="0" />
                </mesh>
                <mesh name="Top_near">
                    <point x="0.799" y="0.4745" z="0.165" />
                    <vec1 x="-1" y="0" z="0" />
                    <vec2 x="0" y="0" z="0" />
                    <vec3 x="0" y="0" z="0" />
                    <size1 length="0.12" distpt="0.04" />
                    <outputdata value="rhop" />
                    <outputfmt value="csv" />
                    <kclimit value="0.5" />
                    <kcdummy value="0" />
                </mesh>
            </gauges>
        </special>
        <parameters>
            <parameter key="SavePosDouble" value="0" />
            <parameter key="Boundary" value="1" />
            <parameter key="StepAlgorithm" value="1" />
            <parameter key="VerletSteps" value="40" />
            <parameter key="Kernel" value="2" />
            <parameter key="ViscoTreatment" value="1" />
            <parameter key="Visco" value="0.01" />
            <parameter key="ViscoBoundFactor" value="1" />
            <parameter key="DensityDT" value="3" />
            <parameter key="DensityDTvalue" value="0.1" />
            <parameter key="Shifting" value="0" />
            <parameter key="CoefDtMin" value="0.05" />
            <parameter key="DtIni" value="0" />
            <parameter key="DtMin" value="0" />
            <parameter key="DtAllParticles" value="0" />
            <parameter key="TimeMax" value="6" />
            <parameter key="TimeOut" value="0.05" />
            <parameter key="PartsOutMax" value="1" />
            <parameter key="RhopOutMin" value="700" />
            <parameter key="RhopOutMax" value="1300" />
            <simulationdomain>
                <posmin x="default" y="default" z="default" />
                <posmax x="default" y="default" z="default + 50%" />
            </simulationdomain>
        </parameters>
    </execution>
</case>
