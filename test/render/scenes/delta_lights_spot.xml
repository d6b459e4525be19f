<scene version="3.0.0">
    <emitter type="spot">
        <rgb name="intensity" value="30, 28, 25"/>
        <float name="cutoff_angle" value="40"/>
        <float name="beam_width" value="25"/>
        <texture name="texture" type="checkerboard">
            <rgb name="color0" value="1"/>
            <rgb name="color1" value="0.3"/>
            <transform name="to_uv">
                <scale x="3" y="3"/>
            </transform>
        </texture>
        <transform name="to_world">
            <lookat origin="-0.5, 4, -1" target="0.3, 0, 0.5" up="0, 0, 1"/>
        </transform>
    </emitter>
    <emitter type="point">
        <point name="position" x="2.5" y="2" z="-1.5"/>
        <rgb name="intensity" value="4, 5, 6"/>
    </emitter>
</scene>
