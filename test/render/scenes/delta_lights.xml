<!-- The textured delta emitters against Mitsuba 3 (test/render/CMakeLists.txt:
     render.mitsuba.own.delta_lights.*): a diffuse floor and a rough sphere lit by a
     projector casting a checkerboard ($emitter = projector), or by a spot light
     with a checkerboard texture and a point light beside it ($emitter = spot). -->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="emitter" value="projector"/>

    <integrator type="path">
        <integer name="max_depth" value="3"/>
    </integrator>

    <sensor type="perspective">
        <float name="fov" value="50"/>
        <transform name="to_world">
            <lookat origin="0, 4, -5" target="0, 0, 0.5" up="0, 1, 0"/>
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

    <shape type="rectangle">
        <transform name="to_world">
            <scale value="6"/>
            <rotate x="1" angle="-90"/>
        </transform>
        <bsdf type="diffuse">
            <rgb name="reflectance" value="0.6, 0.5, 0.4"/>
        </bsdf>
    </shape>

    <shape type="sphere">
        <point name="center" x="0.8" y="0.7" z="0.8"/>
        <float name="radius" value="0.7"/>
        <bsdf type="roughplastic">
            <float name="alpha" value="0.2"/>
            <rgb name="diffuse_reflectance" value="0.2, 0.4, 0.6"/>
        </bsdf>
    </shape>

    <include filename="delta_lights_$emitter.xml"/>
</scene>
