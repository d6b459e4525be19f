<!-- matpreview's preview object: rough plastic under the tiles' height map. -->
<bsdf type="bumpmap">
    <texture type="bitmap" name="arbitrary">
        <string name="filename" value="../../common/textures/floor_tiles_bumpmap.png"/>
        <boolean name="raw" value="true"/>
    </texture>
    <float name="scale" value="0.5"/>
    <bsdf type="roughplastic">
        <float name="alpha" value="0.2"/>
        <rgb name="diffuse_reflectance" value="0.6, 0.5, 0.4"/>
    </bsdf>
</bsdf>
