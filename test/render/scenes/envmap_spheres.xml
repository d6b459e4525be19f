<!-- The envmap and constant emitters against Mitsuba 3 (test/render/CMakeLists.txt:
     render.mitsuba.own.*): a diffuse and a mirror sphere under the museum environment map,
     rotated, seen with the map behind them. $emitter picks the constant emitter instead;
     $hide hides the environment from the camera, as Mitsuba's hide_emitters does. -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="emitter" value="envmap"/>
    <default name="hide" value="false"/>
    <default name="integrator" value="path"/>
    <path value="../../../../shared/data/mitsuba/common"/>

    <integrator type="$integrator">
        <boolean name="hide_emitters" value="$hide"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="70"/>
        <transform name="to_world">
            <lookat origin="0, 1.2, -5" target="0, 0.2, 0" up="0, 1, 0"/>
        </transform>
        <film type="hdrfilm">
            <rfilter type="box"/>
            <integer name="width" value="48"/>
            <integer name="height" value="32"/>
            <string name="pixel_format" value="rgb"/>
        </film>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
    </sensor>

    <shape type="sphere">
        <point name="center" x="-1.1" y="0" z="0"/>
        <float name="radius" value="1"/>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.7, 0.55, 0.4"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="1.1" y="0" z="0"/>
        <float name="radius" value="1"/>
        <bsdf type="conductor">
            <string name="material" value="none"/>
            <rgb name="specular_reflectance" value="0.9, 0.8, 0.7"/>
        </bsdf>
    </shape>

    <include filename="envmap_spheres_$emitter.xml"/>
</scene>
