<?xml version="1.0" encoding="utf-8"?>
<!--
  The Cornell box as Cornell measured it (http://www.graphics.cornell.edu/online/box/data.html):
  geometry in millimetres (cornell-box/*.obj, from cornell-box/make_meshes.py), the
  measured camera (35 mm lens, 25 mm film), and the common RGB conversions of Cornell's
  measured reflectances and emission (docs/renderer.md).

    luisa-render renderer/scenes/cornell-box.xml -D spp=256 -D tall_block=mirror

  Parameters: spp, res (square), max_depth (Mitsuba's: 9 = eight bounces), rr_depth,
  tall_block (white or mirror).
-->
<scene version="3.0.0">
    <default name="spp" value="64"/>
    <default name="res" value="256"/>
    <default name="max_depth" value="9"/>
    <default name="rr_depth" value="3"/>
    <default name="tall_block" value="white"/>

    <integrator type="path">
        <integer name="max_depth" value="$max_depth"/>
        <integer name="rr_depth" value="$rr_depth"/>
    </integrator>

    <sensor type="perspective">
        <string name="fov_axis" value="smaller"/>
        <float name="fov" value="39.3077"/>
        <transform name="to_world">
            <lookat origin="278, 273, -800" target="278, 273, -799" up="0, 1, 0"/>
        </transform>
        <sampler type="independent">
            <integer name="sample_count" value="$spp"/>
        </sampler>
        <film type="hdrfilm">
            <integer name="width" value="$res"/>
            <integer name="height" value="$res"/>
            <rfilter type="box"/>
        </film>
    </sensor>

    <bsdf type="diffuse" id="white">
        <rgb name="reflectance" value="0.725, 0.71, 0.68"/>
    </bsdf>
    <bsdf type="diffuse" id="red">
        <rgb name="reflectance" value="0.63, 0.065, 0.05"/>
    </bsdf>
    <bsdf type="diffuse" id="green">
        <rgb name="reflectance" value="0.14, 0.45, 0.091"/>
    </bsdf>
    <bsdf type="diffuse" id="black">
        <rgb name="reflectance" value="0"/>
    </bsdf>
    <bsdf type="conductor" id="mirror">
        <rgb name="specular_reflectance" value="0.95"/>
    </bsdf>

    <shape type="obj">
        <string name="filename" value="cornell-box/floor.obj"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="cornell-box/ceiling.obj"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="cornell-box/back.obj"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="cornell-box/green-wall.obj"/>
        <ref id="green"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="cornell-box/red-wall.obj"/>
        <ref id="red"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="cornell-box/short-block.obj"/>
        <ref id="white"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="cornell-box/tall-block.obj"/>
        <ref id="$tall_block"/>
    </shape>
    <shape type="obj">
        <string name="filename" value="cornell-box/light.obj"/>
        <ref id="black"/>
        <emitter type="area">
            <rgb name="radiance" value="17, 12, 4"/>
        </emitter>
    </shape>
</scene>
