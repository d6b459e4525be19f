<scene version="3.0.0">
    <emitter type="constant">
        <rgb name="radiance" value="0.8, 1.0, 1.2"/>
    </emitter>
</scene>
