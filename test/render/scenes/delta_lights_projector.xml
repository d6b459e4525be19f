<scene version="3.0.0">
    <emitter type="projector">
        <texture name="irradiance" type="checkerboard">
            <rgb name="color0" value="0.9, 0.8, 0.3"/>
            <rgb name="color1" value="0.1, 0.2, 0.6"/>
            <transform name="to_uv">
                <scale x="4" y="3"/>
            </transform>
        </texture>
        <float name="scale" value="8"/>
        <float name="fov" value="45"/>
        <transform name="to_world">
            <lookat origin="-1, 4, -1" target="0.3, 0, 0.5" up="0, 0, 1"/>
        </transform>
    </emitter>
</scene>
