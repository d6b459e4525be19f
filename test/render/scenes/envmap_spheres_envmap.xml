<scene version="3.0.0">
    <emitter type="envmap">
        <string name="filename" value="textures/museum.exr"/>
        <float name="scale" value="1.5"/>
        <transform name="to_world">
            <rotate y="1" angle="60"/>
            <rotate x="1" angle="-15"/>
        </transform>
    </emitter>
</scene>
